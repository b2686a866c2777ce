// The endpoint's loop tick by tick (runtime::EndpointLoop, docs/runtime.md "One tick"): a
// leader and a follower built as run_endpoint builds them, over the in-memory bus (a
// zero-delay channel), ticked on the test's thread without sleeping. What each tick must do
// is asserted on what it sends, what the other side receives and what the protocol decides.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "fake_device.hpp"
#include "memory_bus.hpp"
#include "run_outcome.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/transport/dds_error.hpp"
#include "test_support.hpp"
#include "ticked_endpoint.hpp"

namespace {

using namespace teleop;
using teleop::testing::FakeDevice;
using teleop::testing::MemoryBus;
using teleop::testing::SharedOrigin;
using teleop::testing::TickedEndpoint;

config::Scenario paper() {
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json");
}

// Everything one side published, as the channel would have received it.
struct Tap {
  Tap(transport::Bus& bus, const char* state_topic) {
    // The in-memory bus delivers teleop/<role>/state to the readers of …/state/delayed.
    sub = bus.state_reader(std::string(state_topic) + "/delayed", "",
                           [this](const transport::WireState& s) { seen.push_back(s); });
  }
  std::vector<transport::WireState> seen;
  std::unique_ptr<transport::Subscription> sub;
};

class EndpointLoopTest : public ::testing::Test {
 protected:
  void SetUp() override {
    s = paper();
    bus = std::make_shared<MemoryBus>();
  }
  std::unique_ptr<TickedEndpoint> make(control::Role role, double duration = 2.0) {
    return std::make_unique<TickedEndpoint>(s, role, dir.path().string(), bus, origin.origin,
                                            duration);
  }
  config::Scenario s;
  std::shared_ptr<MemoryBus> bus;
  teleop::testing::TempDir dir;
  SharedOrigin origin;
};

// Every tick publishes one sample, seq = k, carrying the state the plant was measured in at
// t_k and the torque applied from t_k.
TEST_F(EndpointLoopTest, EveryTickPublishesItsStateWithSeqK) {
  Tap tap(*bus, transport::kLeaderStateTopic);
  auto leader = make(control::Role::kLeader);
  const sim::Endpoint& plant = *leader->parts.plant;
  for (long k = 0; k < 50; ++k) {
    const Eigen::VectorXd q_at_tk = plant.q();  // before the tick integrates to t_k + h
    ASSERT_EQ(leader->loop.k(), k);
    ASSERT_TRUE(leader->tick());
    ASSERT_EQ(tap.seen.size(), static_cast<std::size_t>(k + 1));
    const transport::WireState& w = tap.seen.back();
    EXPECT_EQ(w.seq, k);
    EXPECT_EQ(w.role, transport::kWireLeader);
    EXPECT_EQ(w.session, leader->loop.session());
    EXPECT_NE(w.session, 0u);
    EXPECT_EQ(w.n_joints, s.dof());
    for (int i = 0; i < s.dof(); ++i) {
      EXPECT_EQ(w.q[static_cast<std::size_t>(i)], q_at_tk[i]) << "tick " << k;
      EXPECT_EQ(w.tau[static_cast<std::size_t>(i)], plant.tau()[i]) << "tick " << k;
    }
  }
  EXPECT_EQ(leader->loop.ticks_run(), 50);
  EXPECT_EQ(leader->loop.publish_failures(), 0u);
  // The leader moved (the operator pushes it): the samples are not all the start state.
  EXPECT_GT(std::fabs(tap.seen.back().q[0] - tap.seen.front().q[0]), 1e-9);
  // The end of the run: "stopped", one seq after the last tick.
  leader->loop.send_stopped();
  EXPECT_EQ(tap.seen.back().mode, transport::kWireStopped);
  EXPECT_EQ(tap.seen.back().seq, 50);
}

// The leader's sample of tick k reaches the follower's controller at its tick k (the channel
// has no delay here): the held remote state is the leader's published one, the follower
// engages, and its torque is not the one it computes on the leader's configured start.
TEST_F(EndpointLoopTest, TheReceivedStateReachesTheController) {
  Tap tap(*bus, transport::kLeaderStateTopic);
  auto leader = make(control::Role::kLeader);
  auto follower = make(control::Role::kFollower);
  auto lone_bus = std::make_shared<MemoryBus>();  // a follower that hears nobody
  teleop::testing::TempDir lone_dir;
  TickedEndpoint lone(s, control::Role::kFollower, lone_dir.path().string(), lone_bus,
                      origin.origin, 2.0);
  for (long k = 0; k < 100; ++k) {
    ASSERT_TRUE(leader->tick());
    ASSERT_TRUE(follower->tick());
    ASSERT_TRUE(lone.tick());
    const runtime::RemoteView& remote = follower->parts.remote;
    ASSERT_EQ(remote.sample.seq, k);
    for (int i = 0; i < s.dof(); ++i)
      ASSERT_EQ(remote.sample.q[i], tap.seen.back().q[static_cast<std::size_t>(i)]);
  }
  EXPECT_EQ(follower->parts.protocol.mode(), transport::kWireEngaged);
  EXPECT_EQ(follower->parts.protocol.accepted(), 100u);
  EXPECT_EQ(follower->parts.protocol.rejected(), 0u);
  EXPECT_EQ(follower->loop.live().ticks.load(), 100u);
  // The leader ticks first: at its tick 99 it has the follower's sample of tick 98.
  EXPECT_EQ(leader->parts.remote.echo_seq, 98);
  // The lone follower still couples to the leader's configured start; the real one to the
  // leader as it moved: different torques from the same plant state at t = 0.
  EXPECT_EQ(lone.parts.remote.sample.seq, 0);
  EXPECT_EQ(lone.parts.protocol.accepted(), 0u);
  EXPECT_GT((follower->parts.plant->tau() - lone.parts.plant->tau()).norm(), 1e-9);
}

// A peer that goes silent: the watchdog puts the follower into safe-hold watchdog_timeout
// after the last sample (not before), its own samples say so, the coupling drops to 0.
TEST_F(EndpointLoopTest, ALostPeerLeadsToSafeHoldAfterTheWatchdogTimeout) {
  Tap tap(*bus, transport::kFollowerStateTopic);
  auto leader = make(control::Role::kLeader);
  auto follower = make(control::Role::kFollower);
  const long last_heard_k = 99;
  for (long k = 0; k <= last_heard_k; ++k) {
    ASSERT_TRUE(leader->tick());
    ASSERT_TRUE(follower->tick());
  }
  ASSERT_EQ(follower->parts.protocol.mode(), transport::kWireEngaged);
  // The leader is gone: only the follower ticks.
  const double h = s.control_period, timeout = s.runtime.watchdog_timeout;
  long held_at = -1;
  for (long k = last_heard_k + 1; k < last_heard_k + 1 + 2 * std::lround(timeout / h); ++k) {
    ASSERT_TRUE(follower->tick());
    if (follower->parts.protocol.mode() == transport::kWireSafeHold) {
      held_at = k;
      break;
    }
  }
  ASSERT_GE(held_at, 0) << "never entered safe-hold";
  const double silent_for = static_cast<double>(held_at - last_heard_k) * h;
  EXPECT_GT(silent_for, timeout - 1e-9);
  EXPECT_LE(silent_for, timeout + 2 * h);
  EXPECT_EQ(follower->parts.protocol.holds(runtime::HoldReason::kWatchdog), 1u);
  EXPECT_EQ(follower->parts.protocol.coupling(), 0.0);
  EXPECT_EQ(follower->loop.live().mode.load(), transport::kWireSafeHold);
  EXPECT_EQ(follower->loop.last_heard(), static_cast<double>(last_heard_k) * h);
  ASSERT_FALSE(tap.seen.empty());
  EXPECT_EQ(tap.seen.back().seq, held_at);
  EXPECT_EQ(tap.seen.back().mode, transport::kWireSafeHold);
  EXPECT_EQ(tap.seen[static_cast<std::size_t>(held_at - 1)].mode, transport::kWireEngaged);
}

// The run ends at its last tick K = duration / h (the plant is not integrated past it), or
// early at a tick after stop was set.
TEST_F(EndpointLoopTest, TheRunEndsAtTheLastTickOrWhenStopped) {
  auto leader = make(control::Role::kLeader, 0.01);  // K = 10
  long ticks = 1;
  while (leader->tick()) ++ticks;
  EXPECT_EQ(ticks, 11);
  EXPECT_EQ(leader->loop.k(), 10);
  EXPECT_EQ(leader->loop.ticks_run(), 11);
  EXPECT_FALSE(leader->loop.interrupted());

  auto follower = make(control::Role::kFollower);
  ASSERT_TRUE(follower->tick());
  follower->stop = true;
  EXPECT_FALSE(follower->tick());
  EXPECT_TRUE(follower->loop.interrupted());
  EXPECT_EQ(follower->loop.ticks_run(), 2);
}

// ---- The device outside the process (docs/devices.md) ----

// A leader as today and a follower whose device is external: the fake device answers its
// states on measured_js and reads its commands on servo_jf.
class ExternalDeviceTest : public EndpointLoopTest {
 protected:
  void SetUp() override {
    EndpointLoopTest::SetUp();
    s.device.follower_external = true;
  }
  void start() {
    leader = make(control::Role::kLeader);
    follower = make(control::Role::kFollower);
    device = std::make_unique<FakeDevice>(*bus, follower->parts.boundary, s.follower.q0,
                                          s.control_period, origin.origin.real_t0);
  }
  // Tick k of the pair: the device publishes its state of tick k (unless told otherwise),
  // then the leader and the follower tick.
  void tick(long k, bool device_publishes = true) {
    if (device_publishes) device->publish(k);
    ASSERT_TRUE(leader->tick());
    ASSERT_TRUE(follower->tick());
  }
  std::unique_ptr<TickedEndpoint> leader, follower;
  std::unique_ptr<FakeDevice> device;
};

// Each tick takes the device's state of that tick as the plant's state, publishes it as its
// own sample, and sends one command: the controller's torque on that state, stamped with the
// state's stamp, effort only, dof entries. The tick runs device.phase·h after the device's.
TEST_F(ExternalDeviceTest, EachTickSendsTheControllersTorqueForTheStateOfThatTick) {
  Tap tap(*bus, transport::kFollowerStateTopic);
  start();
  const sim::Endpoint& plant = *follower->parts.plant;
  const Eigen::Vector3d n = follower->parts.force_direction;
  for (long k = 0; k < 60; ++k) {
    ASSERT_EQ(follower->loop.deadline() - origin.origin.mono_t0 -
                  k * std::llround(s.control_period * 1e9),
              std::llround(s.device.phase * s.control_period * 1e9));
    device->publish_wrench(k, (1.0 + 0.1 * k) * n + Eigen::Vector3d(0.0, 3.0, 0.0).cross(n));
    tick(k);
    const transport::DeviceJoints sent = device->state(k);
    ASSERT_EQ(device->commands.size(), static_cast<std::size_t>(k + 1));
    const transport::DeviceJoints& c = device->commands.back();
    EXPECT_EQ(c.stamp_ns, sent.stamp_ns) << "tick " << k;
    EXPECT_EQ(c.n_effort, s.dof());
    EXPECT_EQ(c.n_position, 0);
    EXPECT_EQ(c.n_velocity, 0);
    for (int i = 0; i < s.dof(); ++i) {
      const auto j = static_cast<std::size_t>(i);
      EXPECT_EQ(plant.q()[i], sent.position[j]) << "tick " << k;
      EXPECT_EQ(plant.qd()[i], sent.velocity[j]) << "tick " << k;
      EXPECT_EQ(c.effort[j], plant.tau()[i]) << "tick " << k;
      EXPECT_EQ(tap.seen.back().q[j], sent.position[j]) << "tick " << k;
    }
    // The wrench's component along the environment's line of action is F̂_e.
    EXPECT_NEAR(plant.measured_force(), 1.0 + 0.1 * static_cast<double>(k), 1e-12);
  }
  EXPECT_EQ(follower->loop.commands_sent(), 60u);
  EXPECT_EQ(follower->loop.mode(), transport::kWireEngaged);
  EXPECT_EQ(follower->parts.device_check.accepted(), 60u);
  EXPECT_EQ(follower->parts.device_guard.entries(), 0u);
  // The torques follow the state: not one value sent sixty times.
  EXPECT_GT(std::fabs(device->commands.back().effort[0] - device->commands.front().effort[0]),
            1e-6);
}

// What corrupts the device's state of tick k from some tick on, and the reason it must be
// rejected for.
struct BadState {
  const char* name;
  runtime::DeviceReject reason;
};
void PrintTo(const BadState& b, std::ostream* os) { *os << b.name; }

class ExternalBadStateTest : public ExternalDeviceTest,
                             public ::testing::WithParamInterface<BadState> {
 protected:
  // The device's tick k with the fault of this case.
  void publish_bad(long k) {
    transport::DeviceJoints js = device->state(k);
    switch (GetParam().reason) {
      case runtime::DeviceReject::kStale:
        js.stamp_ns -= std::llround(2 * s.device.state_timeout * 1e9);
        break;
      case runtime::DeviceReject::kSize:
        js.n_position = s.dof() - 1;
        break;
      case runtime::DeviceReject::kNonFinite:
        js.velocity[0] = std::numeric_limits<double>::quiet_NaN();
        break;
      case runtime::DeviceReject::kRange:
        js.position[1] = 2.0 * s.runtime.joint_limit;
        break;
      case runtime::DeviceReject::kSecondSender:
        second->publish(js);
        return;
      case runtime::DeviceReject::kNames:
        misnamed->publish(js);
        return;
      default:
        FAIL();
    }
    device->publish(js);
  }
  void make_other_senders() {
    second = std::make_unique<FakeDevice>(*bus, follower->parts.boundary, s.follower.q0,
                                          s.control_period, origin.origin.real_t0);
    const std::vector<std::string> names(static_cast<std::size_t>(s.dof()), "elbow");
    misnamed = std::make_unique<FakeDevice>(*bus, follower->parts.boundary, s.follower.q0,
                                            s.control_period, origin.origin.real_t0, &names);
  }
  std::unique_ptr<FakeDevice> second, misnamed;
};

// Bad states are rejected and counted by reason, never used: no command while there is no
// valid state, safe-hold (announced on the wire) once none is fresh for state_timeout; when
// valid states return, commands at once (the hold's torque) and the re-arm after rearm_time,
// the coupling ramping back over rearm_ramp.
TEST_P(ExternalBadStateTest, BadStatesHoldTheEndpointUntilValidOnesReturn) {
  Tap tap(*bus, transport::kFollowerStateTopic);
  start();
  make_other_senders();
  const double h = s.control_period;
  const long good_until = 100, bad_ticks = 15;  // 15 ms: within the second sender's takeover
  for (long k = 0; k < good_until; ++k) tick(k);
  ASSERT_EQ(follower->loop.mode(), transport::kWireEngaged);
  const std::size_t commands_before = device->commands.size();
  long held_at = -1;
  for (long k = good_until; k < good_until + bad_ticks; ++k) {
    publish_bad(k);
    tick(k, false);
    if (held_at < 0 && follower->loop.mode() == transport::kWireSafeHold) held_at = k;
  }
  const runtime::DeviceSampleCheck& check = follower->parts.device_check;
  EXPECT_EQ(check.rejected(GetParam().reason), static_cast<std::uint64_t>(bad_ticks));
  EXPECT_EQ(check.rejected_total(), static_cast<std::uint64_t>(bad_ticks));
  EXPECT_EQ(device->commands.size(), commands_before) << "a command without valid state";
  ASSERT_GE(held_at, 0) << "never held";
  // Held once no state is fresh: the last valid one (tick good_until - 1) is state_timeout old.
  const double unheld_for = static_cast<double>(held_at - (good_until - 1)) * h;
  EXPECT_GT(unheld_for, s.device.state_timeout - 1e-9);
  EXPECT_LE(unheld_for, s.device.state_timeout + 2 * h);
  EXPECT_EQ(tap.seen.back().mode, transport::kWireSafeHold);
  EXPECT_EQ(follower->loop.fault(), runtime::kFaultDeviceLost);
  EXPECT_EQ(follower->parts.device_guard.entries(), 1u);
  EXPECT_EQ(follower->loop.live().safe_holds.load(), 1u);
  EXPECT_EQ(follower->parts.protocol.mode(), transport::kWireEngaged) << "the peer is fine";
  // Valid states again: a command for each at once, re-armed after rearm_time.
  const long back = good_until + bad_ticks;
  long rearmed_at = -1;
  for (long k = back; k < back + std::lround((s.runtime.rearm_time + 0.1) / h); ++k) {
    tick(k);
    ASSERT_EQ(device->commands.back().stamp_ns, device->stamp(k));
    if (rearmed_at < 0 && follower->loop.mode() == transport::kWireEngaged) rearmed_at = k;
  }
  EXPECT_EQ(follower->loop.fault(), runtime::kFaultNone);
  ASSERT_GE(rearmed_at, 0) << "never re-armed";
  EXPECT_NEAR(static_cast<double>(rearmed_at - back) * h, s.runtime.rearm_time, 1.5 * h);
  const double c = follower->parts.device_guard.coupling();
  EXPECT_GT(c, 0.0);
  EXPECT_LT(c, 1.0) << "the coupling ramps back in";
}

INSTANTIATE_TEST_SUITE_P(
    Reasons, ExternalBadStateTest,
    ::testing::Values(BadState{"stale", runtime::DeviceReject::kStale},
                      BadState{"size", runtime::DeviceReject::kSize},
                      BadState{"non_finite", runtime::DeviceReject::kNonFinite},
                      BadState{"out_of_range", runtime::DeviceReject::kRange},
                      BadState{"second_sender", runtime::DeviceReject::kSecondSender},
                      BadState{"names", runtime::DeviceReject::kNames}),
    [](const ::testing::TestParamInfo<BadState>& i) { return std::string(i.param.name); });

// A device that stays silent from the start: the endpoint sends nothing and holds once the
// start-up grace (state_timeout) is over.
TEST_F(ExternalDeviceTest, ASilentDeviceHoldsTheEndpointFromTheStart) {
  start();
  long held_at = -1;
  for (long k = 0; k < 20 && held_at < 0; ++k) {
    tick(k, false);
    if (follower->loop.mode() == transport::kWireSafeHold) held_at = k;
  }
  EXPECT_TRUE(device->commands.empty());
  EXPECT_EQ(held_at, std::lround(std::ceil(s.device.state_timeout / s.control_period)));
  EXPECT_EQ(follower->loop.fault(), runtime::kFaultDeviceLost);
}

// Each side's state as sensor_msgs/JointState on <side>/joint_states every
// round(1 / (rate·h)) ticks, internal device or external; none at rate 0, none (and said so)
// on a bus without the boundary's topics.
TEST_F(ExternalDeviceTest, JointStatesAtTheConfiguredRate) {
  s.device.joint_states_rate = 250.0;  // every 4th tick at 1 kHz
  start();
  struct Seen {
    std::vector<transport::DeviceJoints> samples;
    std::unique_ptr<transport::Subscription> sub;
  };
  auto listen = [&](const TickedEndpoint& ep) {
    auto seen = std::make_unique<Seen>();
    seen->sub = bus->device()->joints_reader(
        ep.parts.joint_states_topic, ep.parts.boundary.joint_names, transport::DeviceQos::kDefault,
        [p = seen.get()](const transport::DeviceJoints& j) { p->samples.push_back(j); });
    return seen;
  };
  auto at_leader = listen(*leader), at_follower = listen(*follower);
  EXPECT_EQ(leader->parts.joint_states_topic, "rt/teleop/pair0/leader/joint_states");
  std::vector<Eigen::VectorXd> leader_q;
  for (long k = 0; k < 40; ++k) {
    leader_q.push_back(leader->parts.plant->q());  // the leader's state at t_k
    tick(k);
  }
  ASSERT_EQ(at_leader->samples.size(), 10u);
  ASSERT_EQ(at_follower->samples.size(), 10u);
  for (std::size_t i = 0; i < 10; ++i) {
    const long k = static_cast<long>(4 * i);
    const transport::DeviceJoints& l = at_leader->samples[i];
    EXPECT_TRUE(l.names_match);
    ASSERT_EQ(l.n_name, s.dof());  // the planar arm's names as the writer sent them
    EXPECT_EQ(transport::device_name(l.name[1]), "joint2");
    EXPECT_EQ(l.n_position, s.dof());
    EXPECT_EQ(l.position[0], leader_q[static_cast<std::size_t>(k)][0]) << "tick " << k;
    EXPECT_EQ(at_follower->samples[i].position[1], device->state(k).position[1]) << "tick " << k;
  }
  EXPECT_EQ(leader->loop.joint_states_sent(), 10u);

  s.device.joint_states_rate = 0.0;
  auto off = make(control::Role::kLeader);
  EXPECT_EQ(off->parts.joint_states_every, 0);
  EXPECT_EQ(off->parts.joint_states_off, "device.joint_states_rate is 0");
  s.device.joint_states_rate = 100.0;
  auto plain_bus = std::make_shared<MemoryBus>();
  plain_bus->without_device();
  s.device.follower_external = false;
  TickedEndpoint plain(s, control::Role::kLeader, dir.path().string(), plain_bus, origin.origin,
                       2.0);
  EXPECT_EQ(plain.parts.joint_states_every, 0);
  EXPECT_EQ(plain.parts.joint_states_off, "the transport has no device boundary topics");
  EXPECT_TRUE(plain.tick());
  // A writer the middleware refuses (say, DDS Security permissions without the topic): the
  // endpoint runs without it and says why.
  auto refusing_bus = std::make_shared<MemoryBus>();
  refusing_bus->memory_device().refused_writer_topic = "rt/teleop/pair0/leader/joint_states";
  TickedEndpoint refused(s, control::Role::kLeader, dir.path().string(), refusing_bus,
                         origin.origin, 2.0);
  EXPECT_EQ(refused.parts.joint_states_every, 0);
  EXPECT_NE(refused.parts.joint_states_off.find("refused"), std::string::npos);
  EXPECT_TRUE(refused.tick());
}

// A device that never appears: the endpoint waits for it as for the channel, then throws the
// no-peer error (DdsError, exit 3) naming its topic; run_main prints it, the runner does not.
TEST_F(ExternalDeviceTest, ADeviceThatNeverAppearsThrowsTheNoPeerError) {
  leader = make(control::Role::kLeader, 30.0);  // the channel's side: the follower matches it
  runtime::EndpointRunOptions o =
      teleop::testing::ticked_options(control::Role::kFollower, dir.path().string(), 0, 1.0);
  o.match_timeout = 0.3;
  ::testing::internal::CaptureStderr();
  const std::atomic<bool> stop{false};
  bool dds_error = false;
  const teleop::testing::RunOutcome r = teleop::testing::run_outcome([&] {
    try {
      runtime::run_endpoint(s, o, bus, stop);
    } catch (const transport::DdsError&) {
      dds_error = true;
      throw;
    }
  });
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_TRUE(dds_error);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.error.rfind("no device within 0.3 s: rt/teleop/pair0/follower/measured_js", 0), 0u)
      << r.error;
  EXPECT_EQ(err.find("measured_js"), std::string::npos) << err;
}

// No channel within --match-timeout: DdsError (exit 3) naming the topic it publishes on and
// the one it reads, thrown for run_main to print; the runner prints none of it.
TEST(EndpointRun, NoChannelThrowsTheNoPeerErrorNamingTheTopics) {
  const config::Scenario s = paper();
  teleop::testing::TempDir dir;
  auto bus = std::make_shared<MemoryBus>();
  runtime::EndpointRunOptions o =
      teleop::testing::ticked_options(control::Role::kLeader, dir.path().string(), 0, 1.0);
  o.match_timeout = 0.2;
  const std::atomic<bool> stop{false};
  ::testing::internal::CaptureStderr();
  const teleop::testing::RunOutcome r =
      teleop::testing::run_outcome([&] { runtime::run_endpoint(s, o, bus, stop); });
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.error.rfind(std::string("no DDS peer within 0.2 s: ") + transport::kLeaderStateTopic +
                              " has no reader or ",
                          0),
            0u)
      << r.error;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "leader.json"));
}

// --device takes internal or external; anything else is a usage error naming the option.
TEST(EndpointOptions, ABadDeviceValueIsAUsageErrorNamingTheOption) {
  std::vector<std::string> args{"teleop-follower", "--config", "config/paper.json", "--domain", "0",
                                "--out",           "/tmp",     "--device",          "outside"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStderr();
  const int rc =
      runtime::endpoint_main(static_cast<int>(argv.size()), argv.data(), control::Role::kFollower);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc, 2);
  EXPECT_NE(err.find("--device"), std::string::npos) << err;
}

// A whole run (run_endpoint on threads, real time) with the follower's device external and
// killed half-way: the follower holds, exits 1 naming the topic, and <role>.json says what
// the device did ("device", "safe_hold": {"device_lost"}, "fault": "device_lost").
TEST(EndpointRun, ADeviceLostMidRunIsTheRunsFaultInTheSummary) {
  config::Scenario s = paper();
  s.device.follower_external = true;
  teleop::testing::TempDir dir;
  auto bus = std::make_shared<MemoryBus>();
  const double h = s.control_period, duration = 0.4;
  const std::int64_t t0 = runtime::realtime_ns() + 800'000'000;  // ample set-up time
  FakeDevice device(*bus, runtime::device_boundary(s, control::Role::kFollower, 0), s.follower.q0,
                    h, t0);
  const std::atomic<bool> stop{false};
  auto options = [&](control::Role role) {
    runtime::EndpointRunOptions o =
        teleop::testing::ticked_options(role, dir.path().string(), t0, duration);
    o.match_timeout = 5.0;
    return o;
  };
  int rc_leader = -1;
  teleop::testing::RunOutcome follower_run;
  std::thread leader([&] {
    rc_leader = teleop::testing::run_outcome([&] {
                  runtime::run_endpoint(s, options(control::Role::kLeader), bus, stop);
                }).exit_code;
  });
  ::testing::internal::CaptureStderr();
  std::thread follower([&] {
    follower_run = teleop::testing::run_outcome(
        [&] { runtime::run_endpoint(s, options(control::Role::kFollower), bus, stop); });
  });
  // The device's ticks of the first half, each at its own time t0 + k·h.
  const long last_k = std::lround(0.5 * duration / h);
  for (long k = 0; k <= last_k; ++k) {
    runtime::sleep_until_monotonic(runtime::monotonic_from_realtime(device.stamp(k)));
    device.publish(k);
  }
  leader.join();
  follower.join();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(rc_leader, 0);
  EXPECT_EQ(follower_run.exit_code, 1) << follower_run.error;
  // The fault is thrown (one line of the error, for run_main to print), not printed.
  EXPECT_NE(follower_run.error.find("the device's state on rt/teleop/pair0/follower/measured_js "
                                    "was not valid at the end"),
            std::string::npos)
      << follower_run.error;
  EXPECT_EQ(err.find("measured_js"), std::string::npos) << err;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir.path() / "follower.json"));
  const nlohmann::json& d = j["device"];
  EXPECT_EQ(j["fault"], "device_lost") << j.dump(1);
  EXPECT_EQ(j["mode_at_end"], "safe-hold");
  EXPECT_GE(j["safe_hold"]["device_lost"].get<long>(), 1);
  EXPECT_EQ(d["mode"], "external");
  EXPECT_EQ(d["state_topic"], "rt/teleop/pair0/follower/measured_js");
  EXPECT_EQ(d["state_at_end"], "hold");
  EXPECT_GT(d["states_accepted"].get<long>(), 0);
  // One command per tick that took a state (two states in one late tick: one command).
  EXPECT_GT(d["commands_sent"].get<long>(), 0);
  EXPECT_LE(d["commands_sent"].get<long>(), d["states_accepted"].get<long>());
  EXPECT_LE(d["last_valid_at_s"].get<double>(), 0.5 * duration + 0.01);
  EXPECT_GE(d["ticks_without_state"].get<long>(), std::lround(0.4 * duration / h));
  EXPECT_EQ(d["joint_states"]["every_ticks"], 10);
  EXPECT_GT(d["joint_states"]["published"].get<long>(), 0);
  // Nothing but late states (a loaded machine) may have been refused.
  EXPECT_EQ(d["rejected"]["total"].get<long>(), d["rejected"]["stale"].get<long>());
}

}  // namespace
