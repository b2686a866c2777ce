// teleop-device's run (runtime::run_device; docs/devices.md, "teleop-device") against the
// real endpoints, in one process over the in-memory bus (memory_bus.hpp: a zero-delay
// channel, the boundary's topics delivered at once): the leader as usual, the follower with
// its device external, and the follower's device, each run_* on a thread of its own with
// one --start-at. Without DDS: the wire's own runs are tests/system/test_device_runs.cpp.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "memory_bus.hpp"
#include "run_outcome.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/runtime/device_runner.hpp"
#include "teleop/runtime/endpoint_device.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "test_support.hpp"

namespace {

using namespace teleop;
using nlohmann::json;
using teleop::testing::MemoryBus;

// A handler that stops being called once its reader is destroyed: the in-memory bus keeps
// every handler registered, so that a program that ends before the others (the endpoint
// stopped early) would otherwise be called back after its parts are gone.
template <class Sample>
struct Guard {
  std::mutex mu;
  bool alive = true;
  std::function<void(const Sample&)> handler;
};
template <class Sample>
class GuardedSubscription final : public transport::Subscription {
 public:
  GuardedSubscription(std::shared_ptr<Guard<Sample>> g, std::unique_ptr<transport::Subscription> s)
      : g_(std::move(g)), s_(std::move(s)) {}
  ~GuardedSubscription() override {
    std::lock_guard<std::mutex> lock(g_->mu);
    g_->alive = false;
  }
  int matched() const override { return s_->matched(); }

 private:
  std::shared_ptr<Guard<Sample>> g_;
  std::unique_ptr<transport::Subscription> s_;
};
template <class Sample, class Make>
std::unique_ptr<transport::Subscription> guarded(std::function<void(const Sample&)> h,
                                                 Make&& make) {
  auto g = std::make_shared<Guard<Sample>>();
  g->handler = std::move(h);
  auto sub = make([g](const Sample& x) {
    std::lock_guard<std::mutex> lock(g->mu);
    if (g->alive) g->handler(x);
  });
  return std::make_unique<GuardedSubscription<Sample>>(g, std::move(sub));
}

class GuardedDeviceBus final : public transport::DeviceBus {
 public:
  explicit GuardedDeviceBus(transport::DeviceBus& d) : d_(d) {}
  std::unique_ptr<transport::JointsWriter> joints_writer(const std::string& t,
                                                         const std::vector<std::string>& n,
                                                         transport::DeviceQos q) override {
    return d_.joints_writer(t, n, q);
  }
  std::unique_ptr<transport::Subscription> joints_reader(const std::string& t,
                                                         const std::vector<std::string>& n,
                                                         transport::DeviceQos q,
                                                         transport::JointsHandler h) override {
    return guarded<transport::DeviceJoints>(
        std::move(h), [&](transport::JointsHandler g) { return d_.joints_reader(t, n, q, g); });
  }
  std::unique_ptr<transport::WrenchWriter> wrench_writer(const std::string& t,
                                                         const std::string& f) override {
    return d_.wrench_writer(t, f);
  }
  std::unique_ptr<transport::Subscription> wrench_reader(const std::string& t,
                                                         transport::WrenchHandler h) override {
    return guarded<transport::DeviceWrench>(
        std::move(h), [&](transport::WrenchHandler g) { return d_.wrench_reader(t, g); });
  }
  std::unique_ptr<transport::OperatingStateWriter> operating_state_writer(
      const std::string& t) override {
    return d_.operating_state_writer(t);
  }
  std::unique_ptr<transport::Subscription> operating_state_reader(
      const std::string& t, transport::OperatingStateHandler h) override {
    return guarded<transport::DeviceOperatingState>(
        std::move(h),
        [&](transport::OperatingStateHandler g) { return d_.operating_state_reader(t, g); });
  }

 private:
  transport::DeviceBus& d_;
};

// MemoryBus with every reader guarded.
class GuardedBus final : public transport::Bus {
 public:
  std::unique_ptr<transport::StateWriter> state_writer(const std::string& t,
                                                       const std::string& p) override {
    return bus_.state_writer(t, p);
  }
  std::unique_ptr<transport::Subscription> state_reader(const std::string& t, const std::string& p,
                                                        transport::StateHandler h) override {
    return guarded<transport::WireState>(
        std::move(h), [&](transport::StateHandler g) { return bus_.state_reader(t, p, g); });
  }
  std::unique_ptr<transport::StatusWriter> status_writer() override { return bus_.status_writer(); }
  std::unique_ptr<transport::Subscription> status_reader(transport::StatusHandler h) override {
    return bus_.status_reader(std::move(h));
  }
  std::unique_ptr<transport::StatsWriter> stats_writer() override { return bus_.stats_writer(); }
  std::unique_ptr<transport::Subscription> stats_reader(transport::StatsHandler h) override {
    return bus_.stats_reader(std::move(h));
  }
  transport::DeviceBus* device() noexcept override { return &device_; }

 private:
  MemoryBus bus_;
  GuardedDeviceBus device_{*bus_.device()};
};

json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

// Leader, follower (device external) and the follower's device over one bus; the follower
// endpoint stops at stop_follower_at (run time s, < 0: runs to the end).
struct BoundaryRun {
  BoundaryRun(const std::string& dir, double duration, double stop_follower_at) {
    s = config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json",
                              {"device.follower=external"});
    auto bus = std::make_shared<GuardedBus>();
    runtime::EndpointRunOptions o;
    o.start_at_ns = runtime::realtime_ns() + 800'000'000;
    o.duration = duration;
    o.out_dir = dir;
    o.quiet = true;
    o.rt_priority = o.rx_priority = 0;
    runtime::DeviceRunOptions d;
    d.role = control::Role::kFollower;
    d.start_at_ns = o.start_at_ns;
    d.duration = duration;
    d.out_dir = dir;
    d.quiet = true;
    d.rt_priority = d.rx_priority = 0;
    device = std::thread([this, d, bus] {
      rc_device =
          teleop::testing::run_outcome([&] {
            runtime::run_device(s, d,
                                transport::make_device_server_link(
                                    bus, runtime::device_boundary(s, control::Role::kFollower, 0)),
                                stop_device);
          }).exit_code;
    });
    follower = std::thread([this, o, bus] {
      runtime::EndpointRunOptions fo = o;
      fo.role = control::Role::kFollower;
      rc_follower = teleop::testing::run_outcome([&] {
                      runtime::run_endpoint(s, fo, bus, stop_follower);
                    }).exit_code;
    });
    leader = std::thread([this, o, bus] {
      runtime::EndpointRunOptions lo = o;
      lo.role = control::Role::kLeader;
      rc_leader = teleop::testing::run_outcome([&] {
                    runtime::run_endpoint(s, lo, bus, stop_leader);
                  }).exit_code;
    });
    if (stop_follower_at >= 0) {
      std::this_thread::sleep_for(std::chrono::nanoseconds(
          o.start_at_ns + static_cast<std::int64_t>(stop_follower_at * 1e9) -
          runtime::realtime_ns()));
      stop_follower = true;
    }
    follower.join();
    leader.join();
    device.join();
  }
  config::Scenario s;
  std::atomic<bool> stop_leader{false}, stop_follower{false}, stop_device{false};
  int rc_leader = -1, rc_follower = -1, rc_device = -1;
  std::thread leader, follower, device;
};

// The device runs every tick on the endpoint's commands: each accepted, none rejected, no
// hold; the endpoint takes (nearly) every state. The log and the summary are where they belong.
TEST(DeviceRunner, DeviceAndExternalEndpointRunTogetherOverTheMemoryBus) {
  teleop::testing::TempDir dir;
  const BoundaryRun run(dir.path().string(), 1.0, -1.0);
  EXPECT_EQ(run.rc_device, 0);
  EXPECT_EQ(run.rc_leader, 0);
  const json d = read_json(dir.path() / "follower-device.json");
  ASSERT_FALSE(d.is_discarded());
  EXPECT_EQ(d["role"], "follower");
  EXPECT_EQ(d["first_tick"], 0);
  EXPECT_EQ(d["ticks"], 1001);
  // The first command came before the hold would have begun. At which tick depends on the
  // machine's load (2 ms, one tick late, under a -j2 build here); the boundary's latency is
  // bench/device_latency.sh's to measure.
  EXPECT_LT(d["hold"]["first_command_s"].get<double>(),
            d["hold"]["command_timeout_s"].get<double>())
      << d["hold"].dump();
  EXPECT_EQ(d["operating_state"]["at_end"], "DISABLED");
  EXPECT_GE(d["operating_state"]["samples"].get<int>(), 10);  // 10 Hz over 1 s, and changes
  const json& c = d["commands"];
  EXPECT_EQ(c["latency_us"]["count"], c["accepted"]);
  EXPECT_LT(c["latency_us"]["p50"].get<double>(), 1000.0) << c.dump();  // phase·h = 0.5 ms
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "follower-device.csv"));
  // Every command the endpoint sent was taken, but the one or two in flight at the end, and
  // only the late ones refused (a command's stamp is its state's: stale after 20 ms). The
  // endpoint sends one per state it takes; on a loaded machine without SCHED_FIFO its loop
  // may fall behind, and the device then holds: the timing is the DDS runs' to check
  // (test_device_runs.cpp, serial), the bookkeeping this one's.
  const json f = read_json(dir.path() / "follower.json");
  const double sent = f["device"]["commands_sent"].get<double>();
  EXPECT_GT(sent, 100.0) << f["device"].dump();
  EXPECT_GE(c["taken"].get<double>(), sent - 2) << c.dump();
  EXPECT_EQ(c["rejected"]["total"], c["rejected"]["stale"]) << c.dump();
  EXPECT_EQ(c["taken"].get<double>(),
            c["accepted"].get<double>() + c["rejected"]["total"].get<double>());
  for (const json& e : d["hold"]["episodes"])
    EXPECT_GE(e["from_s"].get<double>() - e["last_command_s"].get<double>(), 0.015) << e.dump();
}

// The endpoint gone 0.5 s into the run: the device holds device.command_timeout (20 ms)
// after its last command, runs to its end and says when.
TEST(DeviceRunner, TheEndpointGoneTheDeviceHoldsWithinItsTimeout) {
  teleop::testing::TempDir dir;
  const BoundaryRun run(dir.path().string(), 1.0, 0.5);
  EXPECT_EQ(run.rc_device, 0);
  const json d = read_json(dir.path() / "follower-device.json");
  ASSERT_FALSE(d.is_discarded());
  EXPECT_EQ(d["ticks"], 1001);
  const json& hold = d["hold"];
  ASSERT_GE(hold["entries"].get<int>(), 1) << hold.dump();
  // The last hold: from after the endpoint stopped to the end of the run.
  const json& e = hold["episodes"][hold["entries"].get<std::size_t>() - 1];
  const double from = e["from_s"].get<double>(), last = e["last_command_s"].get<double>();
  EXPECT_NEAR(last, 0.5, 0.05) << hold.dump();
  EXPECT_GE(from - last, 0.015) << hold.dump();  // 20 ms, in ticks of a loop that may lag
  EXPECT_LE(from - last, 0.040) << hold.dump();
  EXPECT_TRUE(e["to_s"].is_null());
  EXPECT_EQ(d["operating_state"]["at_end"], "DISABLED");
  const json f = read_json(dir.path() / "follower.json");
  EXPECT_EQ(f["interrupted"], true);
}

}  // namespace
