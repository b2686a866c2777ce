// teleop-device's loop tick by tick (runtime::DeviceLoop; docs/devices.md, "teleop-device"
// and "Safety"): the device's parts built as run_device builds them, over a fake server
// link whose commands the test queues and whose published samples it reads, ticked on the
// test's thread. What each tick must do is asserted on what it publishes and on the plant:
// the accepted command applied (clipped to the actuators), every forged one rejected by
// reason and never applied, the hold after device.command_timeout and the way back, and no
// heap allocation in a tick (alloc_counter.hpp).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <thread>

#include "alloc_counter.hpp"
#include "run_outcome.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/runtime/clock.hpp"
#include "teleop/runtime/device_loop.hpp"
#include "teleop/runtime/device_runner.hpp"
#include "teleop/runtime/device_summary.hpp"
#include "teleop/runtime/realtime.hpp"
#include "teleop/transport/dds_error.hpp"
#include "test_support.hpp"

namespace {

using namespace teleop;
using runtime::DeviceReject;
using transport::DeviceJoints;
using transport::DeviceState;

// The device's end of the boundary without DDS: commands from a fixed queue the test fills,
// the newest published samples kept. Nothing here allocates after construction.
class FakeServerLink final : public transport::DeviceServerLink {
 public:
  bool publish_state(const DeviceJoints& s) noexcept override {
    state = s;
    ++states;
    return true;
  }
  bool publish_wrench(const transport::DeviceWrench& w) noexcept override {
    wrench = w;
    ++wrenches;
    return true;
  }
  bool publish_operating_state(const transport::DeviceOperatingState& s) noexcept override {
    op = s;
    ++op_states;
    return true;
  }
  bool take_command(DeviceJoints& out) noexcept override {
    if (head == tail) return false;
    out = queue[head++ % queue.size()];
    return true;
  }
  bool wait_matched(std::chrono::milliseconds) override { return matched; }
  std::uint64_t overflowed() const noexcept override { return 0; }
  std::uint64_t malformed() const noexcept override { return 0; }

  void push(const DeviceJoints& c) { queue[tail++ % queue.size()] = c; }

  std::array<DeviceJoints, 64> queue{};
  std::size_t head = 0, tail = 0;
  DeviceJoints state;
  transport::DeviceWrench wrench;
  transport::DeviceOperatingState op;
  long states = 0, wrenches = 0, op_states = 0;
  bool matched = true;  // whether an endpoint is there
};

config::Scenario paper(const std::vector<std::string>& sets = {}) {
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json", sets);
}

class DeviceLoopTest : public ::testing::Test {
 protected:
  void build(control::Role role, const std::vector<std::string>& sets = {}) {
    s = paper(sets);
    o.role = role;
    o.duration = 5.0;
    o.out_dir = dir.path().string();
    o.quiet = true;
    auto fake = std::make_unique<FakeServerLink>();
    link = fake.get();
    parts = std::make_unique<runtime::DeviceParts>(s, o, std::move(fake));
    origin.mono_t0 = runtime::monotonic_ns();
    origin.real_t0 = runtime::realtime_ns();
    loop = std::make_unique<runtime::DeviceLoop>(*parts, s, o, origin, stop);
  }
  // An effort command echoing the newest published state, from `writer`.
  DeviceJoints command(double e0, double e1, std::uint64_t writer = 7) const {
    DeviceJoints c;
    c.stamp_ns = link->state.stamp_ns;
    c.n_effort = 2;
    c.effort[0] = e0;
    c.effort[1] = e1;
    c.t_receive_ns = runtime::realtime_ns();
    c.writer = writer;
    return c;
  }
  bool tick() { return loop->tick(loop->deadline()); }

  config::Scenario s;
  runtime::DeviceRunOptions o;
  teleop::testing::TempDir dir;
  runtime::TimeOrigin origin;
  const std::atomic<bool> stop{false};
  FakeServerLink* link = nullptr;
  std::unique_ptr<runtime::DeviceParts> parts;
  std::unique_ptr<runtime::DeviceLoop> loop;
};

// Tick k publishes the state measured at t_k with the effort applied up to it; a command
// taken at tick k is applied from t_k and is the effort the next state reports.
TEST_F(DeviceLoopTest, AcceptedCommandIsAppliedAndReportedInTheNextState) {
  build(control::Role::kFollower);
  ASSERT_TRUE(tick());
  EXPECT_EQ(link->states, 1);
  EXPECT_EQ(link->state.n_position, 2);
  EXPECT_DOUBLE_EQ(link->state.position[0], s.follower.q0[0]);
  EXPECT_EQ(loop->state(), DeviceState::kDisabled);  // no command yet
  link->push(command(1.5, -0.5));
  ASSERT_TRUE(tick());
  EXPECT_EQ(loop->state(), DeviceState::kEnabled);
  EXPECT_DOUBLE_EQ(parts->plant->tau()[0], 1.5);
  EXPECT_DOUBLE_EQ(parts->plant->tau()[1], -0.5);
  ASSERT_TRUE(tick());
  EXPECT_DOUBLE_EQ(link->state.effort[0], 1.5);  // measured_js effort: the effort applied
  EXPECT_EQ(parts->check.accepted(), 1u);
  EXPECT_EQ(parts->command_latency.count(), 1u);
  EXPECT_DOUBLE_EQ(loop->first_command(), s.control_period);
}

// The follower's measured_cf is the sensor's force along the environment's line of action.
TEST_F(DeviceLoopTest, FollowerPublishesTheSensedForceAlongTheLineOfAction) {
  build(control::Role::kFollower);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(tick());
  EXPECT_EQ(link->wrenches, 3);
  const model::Vector3 n = parts->plant->environment()->direction();
  for (int a = 0; a < 3; ++a)
    EXPECT_DOUBLE_EQ(link->wrench.force[static_cast<std::size_t>(a)],
                     parts->plant->measured_force() * n[a]);
  EXPECT_EQ(link->wrench.stamp_ns, link->state.stamp_ns);
}

TEST_F(DeviceLoopTest, LeaderPublishesNoWrench) {
  build(control::Role::kLeader);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(tick());
  EXPECT_EQ(link->wrenches, 0);
  EXPECT_EQ(link->states, 3);
}

// Forged commands (wrong size, NaN, other names, implausible, a second sender) are counted
// by reason and never reach the plant: it keeps the effort of the last accepted one.
TEST_F(DeviceLoopTest, ForgedCommandsAreRejectedByReasonAndNeverApplied) {
  build(control::Role::kFollower);
  ASSERT_TRUE(tick());
  link->push(command(1.0, 1.0));
  ASSERT_TRUE(tick());
  DeviceJoints wrong_size = command(9.0, 9.0);
  wrong_size.n_effort = 3;
  DeviceJoints nan = command(std::numeric_limits<double>::quiet_NaN(), 9.0);
  DeviceJoints names = command(9.0, 9.0);
  names.names_match = false;
  DeviceJoints huge = command(1e9, 9.0);
  DeviceJoints second = command(9.0, 9.0, 99);
  for (const DeviceJoints& c : {wrong_size, nan, names, huge, second}) link->push(c);
  ASSERT_TRUE(tick());
  EXPECT_DOUBLE_EQ(parts->plant->tau()[0], 1.0);
  EXPECT_DOUBLE_EQ(parts->plant->tau()[1], 1.0);
  EXPECT_EQ(parts->check.rejected(DeviceReject::kSize), 1u);
  EXPECT_EQ(parts->check.rejected(DeviceReject::kNonFinite), 1u);
  EXPECT_EQ(parts->check.rejected(DeviceReject::kNames), 1u);
  EXPECT_EQ(parts->check.rejected(DeviceReject::kRange), 1u);
  EXPECT_EQ(parts->check.rejected(DeviceReject::kSecondSender), 1u);
  EXPECT_EQ(parts->check.accepted(), 1u);
  EXPECT_EQ(loop->commands_taken(), 6u);
}

// An effort within the plausibility bound but beyond the actuator's limit is clipped to it
// and counted (docs/models.md §7).
TEST_F(DeviceLoopTest, EffortBeyondTheActuatorLimitIsClippedAndCounted) {
  build(control::Role::kFollower);
  const double limit = s.follower.robot.limits.torque[0];
  ASSERT_TRUE(tick());
  link->push(command(2.0 * limit, 0.0));
  ASSERT_TRUE(tick());
  EXPECT_DOUBLE_EQ(parts->plant->tau()[0], limit);
  ASSERT_TRUE(tick());
  EXPECT_GE(parts->plant->saturation().torque_ticks, 1);
}

// No valid command for device.command_timeout: the device holds (PAUSED, zero effort but
// the gravity compensation and a braking damping), the episode is recorded; commands again: they
// are applied and the episode ends.
TEST_F(DeviceLoopTest, HoldsAfterTheCommandTimeoutAndResumes) {
  build(control::Role::kLeader, {"device.command_timeout=0.005"});
  ASSERT_TRUE(tick());
  link->push(command(0.5, 0.5));
  ASSERT_TRUE(tick());
  EXPECT_EQ(loop->state(), DeviceState::kEnabled);
  std::this_thread::sleep_for(std::chrono::milliseconds(8));
  ASSERT_TRUE(tick());
  EXPECT_EQ(loop->state(), DeviceState::kPaused);
  EXPECT_EQ(loop->hold_entries(), 1u);
  // The hold's effort: gravity compensation and the braking damping at the state of the
  // tick (published in it).
  const auto model = config::make_robot(s.leader.robot);
  Eigen::VectorXd q(2), qd(2), g(2);
  q << link->state.position[0], link->state.position[1];
  qd << link->state.velocity[0], link->state.velocity[1];
  model->update(q, qd);
  model->gravity(g);
  const double k = parts->hold_damping;  // λ_min(M(q0)) / (2h): 5.52 N·m·s/rad here
  EXPECT_GT(k, 1.0);
  EXPECT_NEAR(parts->plant->tau()[0], g[0] - k * qd[0], 1e-9);
  EXPECT_NEAR(parts->plant->tau()[1], g[1] - k * qd[1], 1e-9);
  EXPECT_DOUBLE_EQ(loop->holds()[0].from, 2 * s.control_period);
  EXPECT_DOUBLE_EQ(loop->holds()[0].last_command, s.control_period);
  EXPECT_LT(loop->holds()[0].to, 0.0);
  EXPECT_EQ(link->op.state, DeviceState::kPaused);  // published on the change
  link->push(command(0.25, 0.25));
  ASSERT_TRUE(tick());
  EXPECT_EQ(loop->state(), DeviceState::kEnabled);
  EXPECT_DOUBLE_EQ(parts->plant->tau()[0], 0.25);
  EXPECT_DOUBLE_EQ(loop->holds()[0].to, 3 * s.control_period);
}

// operating_state: on every change and at 10 Hz in between.
TEST_F(DeviceLoopTest, OperatingStateOnChangeAndAtTenHertz) {
  build(control::Role::kLeader);
  for (int k = 0; k < 250; ++k) ASSERT_TRUE(tick());
  EXPECT_EQ(link->op_states, 3);  // ticks 0, 100, 200
  link->push(command(0.0, 0.0));
  ASSERT_TRUE(tick());
  EXPECT_EQ(link->op_states, 4);
  EXPECT_EQ(link->op.state, DeviceState::kEnabled);
  loop->finish();
  EXPECT_EQ(link->op.state, DeviceState::kDisabled);
}

// The tick allocates nothing, with commands flowing, rejected, and in the hold (the
// endpoints' TickAllocatesNothing counts the same). The timeout is far above a tick: a loaded
// machine that stalls the test for a few ms between two ticks must not enter the hold early.
TEST_F(DeviceLoopTest, TickAllocatesNothing) {
  build(control::Role::kFollower, {"device.command_timeout=0.05"});
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(tick());  // the first ticks warm everything up
  // The tick's own thread only: the CSV writer thread sizes its buffer once it writes.
  const long before = teleop::testing::t_allocations;
  teleop::testing::g_counting = true;
  for (int k = 0; k < 200; ++k) {
    link->push(command(0.1 * (k % 7), -0.2));
    if (k % 10 == 0) link->push(command(0.1, 0.1, 55));
    ASSERT_TRUE(tick());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(tick());
  teleop::testing::g_counting = false;
  EXPECT_EQ(teleop::testing::t_allocations - before, 0);
  EXPECT_EQ(loop->hold_entries(), 1u);
  EXPECT_GT(parts->check.rejected(DeviceReject::kSecondSender), 0u);
}

// No valid command in the whole run: the summary is written, then RunError (exit 1) naming the
// command topic, for run_main to print; the summary prints none of it.
TEST_F(DeviceLoopTest, NoValidCommandInTheRunThrowsAfterTheSummary) {
  build(control::Role::kFollower);
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(tick());
  loop->finish();
  ASSERT_TRUE(parts->log->close());
  ::testing::internal::CaptureStderr();
  const teleop::testing::RunOutcome r = teleop::testing::run_outcome(
      [&] { runtime::write_device_summary(*parts, *loop, s, o, runtime::RealtimeStatus{}, true); });
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.error, "no valid command on " + parts->command_topic +
                         " in the whole run (0 rejected); the device held throughout");
  EXPECT_TRUE(std::filesystem::is_regular_file(parts->json_path));
}

// A summary that cannot be written (its path is a directory) is a fault too: every fault of the
// run on a line of its own, in one RunError.
TEST_F(DeviceLoopTest, ASummaryThatCannotBeWrittenIsOneOfTheFaultLines) {
  build(control::Role::kFollower);
  ASSERT_TRUE(tick());
  loop->finish();
  ASSERT_TRUE(parts->log->close());
  std::filesystem::create_directory(parts->json_path);
  const teleop::testing::RunOutcome r = teleop::testing::run_outcome(
      [&] { runtime::write_device_summary(*parts, *loop, s, o, runtime::RealtimeStatus{}, true); });
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.error, "cannot write " + parts->json_path + "\nno valid command on " +
                         parts->command_topic +
                         " in the whole run (0 rejected); the device held throughout");
}

// No endpoint within --match-timeout: DdsError (exit 3) naming both topics; no tick, no summary.
// Stopped while waiting: the run returns, without a summary.
TEST(DeviceRun, NoEndpointThrowsTheNoPeerErrorAndAStopReturns) {
  const config::Scenario s = paper();
  teleop::testing::TempDir dir;
  runtime::DeviceRunOptions o;
  o.duration = 1.0;
  o.out_dir = dir.path().string();
  o.quiet = true;
  o.match_timeout = 0.2;
  o.rt_priority = o.rx_priority = 0;
  auto unmatched = [] {
    auto link = std::make_unique<FakeServerLink>();
    link->matched = false;
    return link;
  };
  const std::atomic<bool> go{false}, stopped{true};
  bool dds_error = false;
  ::testing::internal::CaptureStderr();
  const teleop::testing::RunOutcome r = teleop::testing::run_outcome([&] {
    try {
      runtime::run_device(s, o, unmatched(), go);
    } catch (const transport::DdsError&) {
      dds_error = true;
      throw;
    }
  });
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_TRUE(dds_error);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.error.rfind("no DDS peer within 0.2 s: /teleop/pair0/follower/measured_js has no "
                          "reader or /teleop/pair0/follower/servo_jf no writer (is "
                          "teleop-follower running with --device external",
                          0),
            0u)
      << r.error;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "follower-device.json"));
  const teleop::testing::RunOutcome stop =
      teleop::testing::run_outcome([&] { runtime::run_device(s, o, unmatched(), stopped); });
  EXPECT_EQ(stop.exit_code, 0) << stop.error;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "follower-device.json"));
}

// Matched after the whole run was over (--start-at 2 s ago, 1 s long): RunError (exit 1), no tick.
TEST(DeviceRun, MatchedAfterTheRunWasOverThrowsARunError) {
  const config::Scenario s = paper();
  teleop::testing::TempDir dir;
  runtime::DeviceRunOptions o;
  o.start_at_ns = runtime::realtime_ns() - 2'000'000'000;
  o.duration = 1.0;
  o.out_dir = dir.path().string();
  o.quiet = true;
  o.rt_priority = o.rx_priority = 0;
  const std::atomic<bool> go{false};
  ::testing::internal::CaptureStderr();
  const teleop::testing::RunOutcome r = teleop::testing::run_outcome(
      [&] { runtime::run_device(s, o, std::make_unique<FakeServerLink>(), go); });
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.error,
            "the run (1 s from --start-at) was over before the endpoint matched; no tick ran");
  // The late start itself is a progress line of the runner's.
  EXPECT_NE(err.find("teleop-device: matched 2"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "follower-device.json"));
}

}  // namespace
