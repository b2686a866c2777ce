// The endpoints' real-time loop allocates nothing in steady state (docs/conventions.md,
// "Real-time code"; issue 3: "Nothing in the tick allocates or blocks"). A leader and a
// follower run runtime::run_endpoint in two threads over an in-memory bus (a zero-delay
// channel: a state written on teleop/<role>/state is delivered at once to the readers of
// teleop/<role>/state/delayed), and every call of the global operator new in the whole
// process is counted while both loops are running. The in-memory bus itself allocates
// nothing after set-up, so any count is the loop's, the log writer's or the status
// thread's. TickAllocatesNothing counts the same over EndpointLoop::tick() called directly.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "fake_device.hpp"
#include "memory_bus.hpp"
#include "run_outcome.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/io/run_logs.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/program.hpp"
#include "test_support.hpp"
#include "ticked_endpoint.hpp"

namespace {

using namespace teleop;
using teleop::testing::g_allocations;
using teleop::testing::g_counting;

using teleop::testing::MemoryBus;

// Options of an in-process endpoint for these tests: no real-time set-up, quiet.
runtime::EndpointRunOptions test_options(const std::string& out_dir, double start_in_s,
                                         double duration) {
  runtime::EndpointRunOptions o;
  o.start_at_ns = runtime::realtime_ns() + static_cast<std::int64_t>(start_in_s * 1e9);
  o.duration = duration;
  o.out_dir = out_dir;
  o.quiet = true;
  o.rt_priority = 0;  // no mlockall / SCHED_FIFO in a unit test
  o.rx_priority = 0;
  return o;
}

// Leader and follower, each run_endpoint on a thread of its own, over one bus.
struct PairRun {
  PairRun(const config::Scenario& s, const runtime::EndpointRunOptions& o,
          const std::shared_ptr<MemoryBus>& bus) {
    leader = std::thread([this, &s, o, bus] {
      runtime::EndpointRunOptions lo = o;
      lo.role = control::Role::kLeader;
      rc_leader =
          teleop::testing::run_outcome([&] { runtime::run_endpoint(s, lo, bus, stop); }).exit_code;
    });
    follower = std::thread([this, &s, o, bus] {
      runtime::EndpointRunOptions fo = o;
      fo.role = control::Role::kFollower;
      rc_follower =
          teleop::testing::run_outcome([&] { runtime::run_endpoint(s, fo, bus, stop); }).exit_code;
    });
  }
  void join() {
    leader.join();
    follower.join();
  }
  const std::atomic<bool> stop{false};
  int rc_leader = -1, rc_follower = -1;
  std::thread leader, follower;
};

// A run whose set-up took longer than its lead time ends before an endpoint matched: no
// tick of it ran, it exits 1 and writes no <role>.json ("the run ... was over before the
// DDS endpoints matched"); its peer, if it got to run, heard nothing and exits 1 too. Only
// that case is retried; any other failure is reported.
bool set_up_too_late(const PairRun& run, const std::filesystem::path& dir) {
  const bool leader_never_ran = run.rc_leader == 1 && !std::filesystem::exists(dir / "leader.json");
  const bool follower_never_ran =
      run.rc_follower == 1 && !std::filesystem::exists(dir / "follower.json");
  return leader_never_ran || follower_never_ran;
}

// One case: a scenario file under config/, a controller, and overrides.
struct AllocCase {
  const char* name;  // the test's name suffix
  const char* config;
  const char* controller;
  std::vector<std::string> sets;
  bool in_contact = false;  // the follower's tool touches the plate in the window
};
void PrintTo(const AllocCase& c, std::ostream* os) { *os << c.name; }

class RuntimeAlloc : public ::testing::TestWithParam<AllocCase> {};

// The case's scenario, with 20 ms of constant delay each way (the in-memory bus adds none).
config::Scenario alloc_scenario(const AllocCase& c) {
  std::vector<std::string> sets{std::string("controller.type=") + c.controller,
                                R"(delay.forward={"type":"constant","value":0.02})",
                                R"(delay.backward={"type":"constant","value":0.02})"};
  sets.insert(sets.end(), c.sets.begin(), c.sets.end());
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/" + c.config, sets);
}

TEST_P(RuntimeAlloc, SteadyStateLoopsAllocateNothing) {
  const config::Scenario s = alloc_scenario(GetParam());
  // Count from run time 0.15 s to 0.45 s: both loops are running, samples flow (the
  // in-memory channel has no delay), the log writer writes, the status thread reports.
  // The count proves something only if both loops had started before 0.15 s (their first
  // tick is in the JSON): on a loaded machine the set-up can run late, into the window,
  // and then the run is repeated with a longer lead time.
  // The lead time triples with each attempt (0.3 to 8.1 s): under ThreadSanitizer on the
  // loaded 2-core VM the set-up took 3.5 s.
  double lead = 0.3;
  for (int attempt = 0; attempt < 4; ++attempt, lead *= 3.0) {
    SCOPED_TRACE("attempt " + std::to_string(attempt));
    teleop::testing::TempDir dir;
    auto bus = std::make_shared<MemoryBus>();
    const runtime::EndpointRunOptions o = test_options(dir.path().string(), lead, 0.6);
    PairRun run(s, o, bus);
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
    run.join();
    if (set_up_too_late(run, dir.path())) continue;
    EXPECT_EQ(run.rc_leader, 0);
    EXPECT_EQ(run.rc_follower, 0);
    const auto json_of = [&](const char* f) {
      return nlohmann::json::parse(std::ifstream(dir.path() / f));
    };
    const nlohmann::json lj = json_of("leader.json"), fj = json_of("follower.json");
    if (lj["first_tick"].get<long>() > 100 || fj["first_tick"].get<long>() > 100) continue;
    EXPECT_EQ(counted, 0) << "allocations while the loops ran";
    // The loops really ran and exchanged samples (else the test would prove nothing): the
    // follower accepted the leader's samples and never fell into safe-hold for a fault
    // (at the very end it may hold: the leader's "stopped" sample can come first).
    EXPECT_GT(fj["accepted"].get<long>(), 300) << fj.dump(1);
    EXPECT_EQ(fj["safe_hold_entries"].get<long>(), 0) << fj.dump(1);
    if (GetParam().in_contact) {
      // The contact path really ran in the window: ticks with F_e > 0 and ticks without.
      const io::CsvTable f = io::read_csv_table((dir.path() / "follower.csv").string());
      const int t = f.column("t"), fe = f.column("fe");
      ASSERT_GE(t, 0);
      ASSERT_GE(fe, 0);
      long rows = 0, touching = 0;
      for (std::size_t r = 0; r < f.rows(); ++r) {
        const double tr = f.row(r)[t];
        if (tr < 0.15 || tr > 0.45) continue;
        ++rows;
        if (f.row(r)[fe] > 0.0) ++touching;
      }
      EXPECT_GT(rows, 250);
      EXPECT_GT(touching, 50) << "the tool hardly touched the plate in the counted window";
      EXPECT_LT(touching, rows) << "the tool never left the plate: no transition counted";
    }
    return;
  }
  FAIL() << "the loops never started before the counting window in 4 attempts";
}

// Until the log's writer thread wrote its first row (at most 10 s).
void wait_until_writing(const runtime::CsvLogWriter& log) {
  for (int i = 0; i < 10'000 && log.rows_written() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_GT(log.rows_written(), 0u) << "the log writer never wrote";
}

// A leader and a follower ticked in turn on this thread (each tick at its own deadline)
// over one in-memory bus, run time 0 now, 0.6 s long.
struct TickedPair {
  explicit TickedPair(const config::Scenario& s)
      : leader(s, control::Role::kLeader, dir.path().string(), bus, origin.origin, 0.6),
        follower(s, control::Role::kFollower, dir.path().string(), bus, origin.origin, 0.6) {}

  /// Ticks k = 0 .. end − 1, before_tick(k) before each pair of ticks and after_tick(k) after
  /// it, and counts every allocation of the process from tick `begin` on (the CSV writer
  /// threads' included: as in a real run they are writing by then). False if a loop ended
  /// before `end`.
  template <class Before, class After>
  bool run_counting(long begin, long end, Before&& before_tick, After&& after_tick) {
    bool ran = true;
    for (long k = 0; k < end && ran; ++k) {
      if (k == begin) {
        wait_until_writing(*leader.parts.log);
        wait_until_writing(*follower.parts.log);
        g_allocations = 0;
        g_counting = true;
      }
      before_tick(k);
      ran = leader.tick() && follower.tick();
      after_tick(k);
    }
    g_counting = false;
    return ran;
  }

  teleop::testing::TempDir dir;
  std::shared_ptr<MemoryBus> bus = std::make_shared<MemoryBus>();
  const teleop::testing::SharedOrigin origin;
  teleop::testing::TickedEndpoint leader, follower;
};

// The same for EndpointLoop::tick() itself, without threads or clocks in the way. Every
// allocation of the process is counted from run time 0.15 s to 0.45 s; the ticks are the
// same whatever the machine's load.
TEST_P(RuntimeAlloc, TickAllocatesNothing) {
  const config::Scenario s = alloc_scenario(GetParam());
  TickedPair pair(s);
  const long begin = std::lround(0.15 / s.control_period);
  const long end = std::lround(0.45 / s.control_period);
  long touching = 0;
  const bool ran = pair.run_counting(
      begin, end, [](long) {},
      [&](long k) {
        if (k >= begin && pair.follower.parts.plant->true_force() > 0.0) ++touching;
      });
  ASSERT_TRUE(ran) << "a loop ended before run time 0.45 s";
  EXPECT_EQ(g_allocations.load(), 0) << "allocations in the ticks";
  // The ticks really exchanged samples and stayed engaged (else the count proves little).
  const runtime::PeerProtocol& fp = pair.follower.parts.protocol;
  EXPECT_EQ(fp.accepted(), static_cast<std::uint64_t>(end));
  EXPECT_EQ(fp.safe_hold_entries(), 0u);
  EXPECT_EQ(fp.mode(), transport::kWireEngaged);
  if (GetParam().in_contact) {
    // The contact path ran in the window: ticks with F_e > 0 and ticks without.
    EXPECT_GT(touching, 50) << "the tool hardly touched the plate in the counted window";
    EXPECT_LT(touching, end - begin) << "the tool never left the plate: no transition counted";
  }
}

// The same with both devices external (docs/devices.md): each tick takes the device's
// states through the check, sends its command and, every 10th tick, its joint_states sample;
// the fake devices (fake_device.hpp) answer over the in-memory bus without allocating.
TEST_P(RuntimeAlloc, ExternalDeviceTickAllocatesNothing) {
  config::Scenario s = alloc_scenario(GetParam());
  s.device.leader_external = s.device.follower_external = true;
  TickedPair pair(s);
  const double h = s.control_period;
  const std::int64_t t0 = pair.origin.origin.real_t0;
  teleop::testing::FakeDevice leader_device(*pair.bus, pair.leader.parts.boundary, s.leader.q0, h,
                                            t0);
  teleop::testing::FakeDevice follower_device(*pair.bus, pair.follower.parts.boundary,
                                              s.follower.q0, h, t0);
  const long begin = std::lround(0.15 / h);
  const long end = std::lround(0.45 / h);
  const Eigen::Vector3d push = 2.0 * pair.follower.parts.force_direction;
  const bool ran = pair.run_counting(
      begin, end,
      [&](long k) {
        leader_device.publish(k);
        follower_device.publish(k);
        follower_device.publish_wrench(k, push);
      },
      [](long) {});
  ASSERT_TRUE(ran) << "a loop ended before run time 0.45 s";
  EXPECT_EQ(g_allocations.load(), 0) << "allocations in the ticks";
  // The boundary really ran: a command per state, every state accepted, no hold.
  for (const teleop::testing::TickedEndpoint* ep : {&pair.leader, &pair.follower}) {
    EXPECT_EQ(ep->loop.commands_sent(), static_cast<std::uint64_t>(end));
    EXPECT_EQ(ep->parts.device_check.accepted(), static_cast<std::uint64_t>(end));
    EXPECT_EQ(ep->parts.device_guard.entries(), 0u);
    EXPECT_GT(ep->loop.joint_states_sent(), 0u);
  }
  EXPECT_EQ(leader_device.commands.size(), static_cast<std::size_t>(end));
  EXPECT_EQ(pair.follower.parts.protocol.mode(), transport::kWireEngaged);
  EXPECT_NEAR(pair.follower.parts.plant->measured_force(), 2.0, 1e-12);
}

// The paper's 2-link arm, and the Franka Panda of the cutting experiment through KDL
// (docs/models.md §8–10): 7 joints, the plate raised 5 mm above the tool's start, so that
// the follower bounces on it (plate force, friction, Jᵀ F, and the transitions in and out
// of contact) throughout the counted window.
const std::vector<std::string> kPandaInContact{R"(environment.point=[0,0,0.225])"};
INSTANTIATE_TEST_SUITE_P(Controllers, RuntimeAlloc,
                         ::testing::Values(AllocCase{"afpd_d", "paper.json", "afpd_d", {}},
                                           AllocCase{"pd_d", "paper.json", "pd_d", {}},
                                           AllocCase{"p_d", "paper.json", "p_d", {}},
                                           AllocCase{"wave", "paper.json", "wave", {}},
                                           AllocCase{"tdpa", "paper.json", "tdpa", {}},
                                           AllocCase{"Panda_afpd_d", "experiment_panda.json",
                                                     "afpd_d", kPandaInContact, true},
                                           AllocCase{"Panda_pd_d", "experiment_panda.json", "pd_d",
                                                     kPandaInContact, true}),
                         [](const ::testing::TestParamInfo<AllocCase>& i) {
                           return std::string(i.param.name);
                         });

// A write the middleware refuses is counted, not lost silently: the leader's writer
// refuses everything, so every sample it tried (each tick and the final "stopped" one) is a
// publish failure, and the follower, which never hears from it, counts none of its own.
TEST(RuntimePublish, RefusedWritesAreCounted) {
  teleop::testing::TempDir dir;
  config::Scenario s = config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json");
  auto bus = std::make_shared<MemoryBus>();
  bus->refused_topic = transport::kLeaderStateTopic;
  // Ample set-up time, and more if it was not enough (sanitizer builds on a loaded VM).
  int rc_leader = -1, rc_follower = -1;
  for (double lead = 1.0; lead < 30.0; lead *= 3.0) {
    PairRun run(s, test_options(dir.path().string(), lead, 0.3), bus);
    run.join();
    rc_leader = run.rc_leader;
    rc_follower = run.rc_follower;
    if (!set_up_too_late(run, dir.path())) break;
  }
  EXPECT_EQ(rc_leader, 0);
  EXPECT_EQ(rc_follower, 0);
  ASSERT_TRUE(std::filesystem::exists(dir.path() / "leader.json")) << "no run started in time";
  const nlohmann::json lj = nlohmann::json::parse(std::ifstream(dir.path() / "leader.json"));
  const nlohmann::json fj = nlohmann::json::parse(std::ifstream(dir.path() / "follower.json"));
  // Every sample it tried; ticks far behind their deadline (a loaded machine) are not tried.
  EXPECT_EQ(lj["publish_failures"].get<long>() + lj["late_unpublished"].get<long>(),
            lj["ticks"].get<long>() + 1)
      << lj.dump(1);
  EXPECT_EQ(fj["publish_failures"].get<long>(), 0);
  EXPECT_EQ(fj["samples_received"].get<long>(), 0) << "nothing got through";
}

}  // namespace
