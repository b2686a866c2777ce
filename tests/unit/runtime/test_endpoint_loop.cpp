// The endpoint's loop tick by tick (runtime::EndpointLoop, docs/runtime.md "One tick"): a
// leader and a follower built as run_endpoint builds them, over the in-memory bus (a
// zero-delay channel), ticked on the test's thread without sleeping. What each tick must do
// is asserted on what it sends, what the other side receives and what the protocol decides.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "memory_bus.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "test_support.hpp"
#include "ticked_endpoint.hpp"

namespace {

using namespace teleop;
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

}  // namespace
