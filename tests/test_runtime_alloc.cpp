// The endpoints' real-time loop allocates nothing in steady state (conventions.md,
// "Real-time code"; issue 3: "Nothing in the tick allocates or blocks"). A leader and a
// follower run runtime::run_endpoint in two threads over an in-memory bus (a zero-delay
// channel: a state written on teleop/<role>/state is delivered at once to the readers of
// teleop/<role>/state/delayed), and every call of the global operator new in the whole
// process is counted while both loops are running. The in-memory bus itself allocates
// nothing after set-up, so any count is the loop's, the log writer's or the status
// thread's.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <list>
#include <map>
#include <mutex>
#include <thread>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/program.hpp"
#include "test_support.hpp"

namespace {

using namespace teleop;
using teleop::testing::g_allocations;
using teleop::testing::g_counting;

struct Topic {
  std::mutex mu;                                // set-up only: registration, never taken by publish
  std::list<transport::StateHandler> handlers;  // stable addresses
  std::atomic<int> readers{0}, writers{0};
};

class MemoryBus final : public transport::Bus {
 public:
  class Writer final : public transport::StateWriter {
   public:
    Writer(Topic& own, Topic& target) : own_(own), target_(target) { ++own_.writers; }
    void publish(const transport::WireState& s) noexcept override {
      transport::WireState rx = s;
      rx.t_receive_ns = runtime::realtime_ns();
      const int n = target_.readers.load();
      int i = 0;
      for (auto it = target_.handlers.begin(); i < n; ++it, ++i) (*it)(rx);
    }
    int matched() const override { return target_.readers.load(); }

   private:
    Topic& own_;
    Topic& target_;
  };
  class Reader final : public transport::Subscription {
   public:
    explicit Reader(Topic& source) : source_(source) {}
    int matched() const override { return source_.writers.load(); }

   private:
    Topic& source_;
  };
  struct NullStatus final : transport::StatusWriter {
    void publish(const transport::StatusReport&) override {}
  };
  struct NullStats final : transport::StatsWriter {
    void publish(const transport::ChannelStatsReport&) override {}
  };

  // One pair only here: the partition is ignored.
  std::unique_ptr<transport::StateWriter> state_writer(const std::string& topic,
                                                       const std::string&) override {
    return std::make_unique<Writer>(get(topic), get(topic + "/delayed"));
  }
  std::unique_ptr<transport::Subscription> state_reader(const std::string& topic,
                                                        const std::string&,
                                                        transport::StateHandler h) override {
    Topic& t = get(topic);
    {
      std::lock_guard<std::mutex> lock(t.mu);
      t.handlers.push_back(std::move(h));
    }
    ++t.readers;
    const std::string source = topic.substr(0, topic.size() - std::string("/delayed").size());
    return std::make_unique<Reader>(get(source));
  }
  std::unique_ptr<transport::StatusWriter> status_writer() override {
    return std::make_unique<NullStatus>();
  }
  std::unique_ptr<transport::Subscription> status_reader(transport::StatusHandler) override {
    return nullptr;
  }
  std::unique_ptr<transport::StatsWriter> stats_writer() override {
    return std::make_unique<NullStats>();
  }
  std::unique_ptr<transport::Subscription> stats_reader(transport::StatsHandler) override {
    return nullptr;
  }

 private:
  Topic& get(const std::string& name) {
    std::lock_guard<std::mutex> lock(mu_);
    return topics_[name];
  }
  std::mutex mu_;
  std::map<std::string, Topic> topics_;
};

class RuntimeAlloc : public ::testing::TestWithParam<const char*> {};

TEST_P(RuntimeAlloc, SteadyStateLoopsAllocateNothing) {
  teleop::testing::TempDir dir;
  config::Scenario s =
      config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json",
                            {std::string("controller.type=") + GetParam(),
                             R"(delay.forward={"type":"constant","value":0.02})",
                             R"(delay.backward={"type":"constant","value":0.02})"});
  auto bus = std::make_shared<MemoryBus>();
  const std::atomic<bool> stop{false};
  runtime::EndpointRunOptions o;
  o.start_at_ns = runtime::realtime_ns() + 300'000'000;
  o.duration = 0.6;
  o.out_dir = dir.path().string();
  o.quiet = true;
  o.rt_priority = 0;  // no mlockall / SCHED_FIFO in a unit test
  o.rx_priority = 0;
  int rc_l = -1, rc_f = -1;
  std::thread leader([&] {
    runtime::EndpointRunOptions lo = o;
    lo.role = control::Role::kLeader;
    rc_l = runtime::run_endpoint(s, lo, bus, stop);
  });
  std::thread follower([&] {
    runtime::EndpointRunOptions fo = o;
    fo.role = control::Role::kFollower;
    rc_f = runtime::run_endpoint(s, fo, bus, stop);
  });
  // Count from run time 0.15 s to 0.45 s: both loops are running, samples flow (the
  // in-memory channel has no delay), the log writer writes, the status thread reports.
  auto sleep_until = [&](double t) {
    std::this_thread::sleep_for(std::chrono::nanoseconds(
        o.start_at_ns + static_cast<std::int64_t>(t * 1e9) - runtime::realtime_ns()));
  };
  sleep_until(0.15);
  g_allocations = 0;
  g_counting = true;
  sleep_until(0.45);
  g_counting = false;
  const long counted = g_allocations.load();
  leader.join();
  follower.join();
  EXPECT_EQ(rc_l, 0);
  EXPECT_EQ(rc_f, 0);
  EXPECT_EQ(counted, 0) << "allocations while the loops ran";
  // The loops really ran and exchanged samples (else the test would prove nothing).
  const std::string fj =
      teleop::testing::run_command("cat " + dir.path().string() + "/follower.json").output;
  EXPECT_NE(fj.find("\"mode_at_end\": \"engaged\""), std::string::npos) << fj;
}

INSTANTIATE_TEST_SUITE_P(Controllers, RuntimeAlloc, ::testing::Values("afpd_d", "pd_d", "p_d"));

}  // namespace
