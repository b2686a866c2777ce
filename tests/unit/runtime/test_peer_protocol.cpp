// runtime::PeerProtocol transition by transition with a fake clock (docs/runtime.md,
// "Receive-side protocol"): the sample checks, the session lock, the seq and t_send windows,
// the position step, the watchdog, safe-hold and the ramped re-arm, restarts, duplicate
// peers and a peer that is never heard. Each case is one of the faults of issue 10.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "teleop/runtime/peer_protocol.hpp"
#include "teleop/util/error.hpp"

namespace {

using teleop::runtime::HoldReason;
using teleop::runtime::PeerProtocol;
using teleop::runtime::PeerProtocolConfig;
using teleop::runtime::RejectReason;
using teleop::transport::WireState;
namespace tp = teleop::transport;
namespace rt = teleop::runtime;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;  // run time 0, epoch ns
constexpr double kH = 1e-3;
constexpr double kDelay = 0.05;  // the channel's constant delay in these cases

PeerProtocolConfig config() {
  PeerProtocolConfig c;
  c.pair = 3;
  c.remote_role = tp::kWireLeader;
  c.dof = 2;
  c.period = kH;
  c.max_delay = 0.1;
  c.max_clock_offset = 0.01;
  c.watchdog_timeout = 0.2;
  c.rearm_time = 0.5;
  c.rearm_ramp = 1.0;
  c.t0_realtime_ns = kT0;
  c.initial_q[0] = 0.1;  // where the Sender below starts
  c.initial_q[1] = -0.2;
  return c;
}

std::int64_t at(double t) { return kT0 + static_cast<std::int64_t>(std::llround(t * 1e9)); }

// A leader: one session, seq = its tick, q moving slowly.
struct Sender {
  std::uint64_t session = 0x1234'5678'9abc'def0ULL;
  // The sample of tick k as it arrives at receiver time k·h + delay.
  WireState at_tick(std::int64_t k, double delay = kDelay) const {
    WireState s;
    s.pair = 3;
    s.role = tp::kWireLeader;
    s.session = session;
    s.seq = k;
    s.t_send_ns = at(static_cast<double>(k) * kH);
    s.t_receive_ns = at(static_cast<double>(k) * kH + delay);
    s.mode = tp::kWireEngaged;
    s.n_joints = 2;
    s.n_force = 1;
    s.q[0] = 0.1 + 1e-4 * static_cast<double>(k);
    s.q[1] = -0.2;
    return s;
  }
};

// Drives the protocol tick by tick: offers what arrived by each tick, then updates.
struct Receiver {
  PeerProtocol p{config()};
  std::int64_t k = 0;  // the receiver's next tick
  std::vector<PeerProtocol::Step> steps;
  double t() const { return static_cast<double>(k) * kH; }
  // One tick: the given samples, then the mode machine.
  PeerProtocol::Step tick(const std::vector<WireState>& arrived = {}) {
    for (const WireState& s : arrived) p.offer(s, t());
    const PeerProtocol::Step st = p.update(t());
    steps.push_back(st);
    ++k;
    return st;
  }
  // Ticks until run time `until` with the sender's stream flowing (delay kDelay).
  void run_flowing(const Sender& snd, double until) {
    while (t() < until - 1e-12) {
      const std::int64_t sent = static_cast<std::int64_t>(std::llround((t() - kDelay) / kH));
      tick(sent >= 0 ? std::vector<WireState>{snd.at_tick(sent)} : std::vector<WireState>{});
    }
  }
  void run_silent(double until) {
    while (t() < until - 1e-12) tick();
  }
};

TEST(PeerProtocol, AFlowingStreamEngagesAtTheFirstSampleAndIsAllAccepted) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.05);
  EXPECT_EQ(r.p.mode(), tp::kWireStarting) << "nothing has arrived in the first d";
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0) << "starting couples to the configured initial state";
  r.run_flowing(s, 1.0);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_EQ(r.p.accepted(), 950u) << "ticks 50..999 received seq 0..949";
  EXPECT_EQ(r.p.rejected(), 0u);
  EXPECT_EQ(r.p.lost(), 0u);
  EXPECT_EQ(r.p.sessions(), 1u);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u);
  EXPECT_EQ(r.p.fault(), rt::kFaultNone);
}

TEST(PeerProtocol, MalformedSamplesAreRejectedByReason) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.3);
  const WireState good = s.at_tick(300);
  struct Case {
    RejectReason why;
    void (*spoil)(WireState&);
  };
  const Case cases[] = {
      {RejectReason::kPair, [](WireState& w) { w.pair = 4; }},
      {RejectReason::kRole, [](WireState& w) { w.role = tp::kWireFollower; }},
      {RejectReason::kDof, [](WireState& w) { w.n_joints = 3; }},
      {RejectReason::kDof, [](WireState& w) { w.n_force = 7; }},
      {RejectReason::kNonFinite, [](WireState& w) { w.qd[1] = std::nan(""); }},
      {RejectReason::kNonFinite, [](WireState& w) { w.force[0] = INFINITY; }},
      {RejectReason::kJointLimits, [](WireState& w) { w.q[0] = 7.0; }},
      {RejectReason::kJointLimits, [](WireState& w) { w.qd[0] = 101.0; }},
      {RejectReason::kSession, [](WireState& w) { w.session = 0; }},
      {RejectReason::kWireVersion, [](WireState& w) { w.wire_version = 1; }},
      {RejectReason::kWireVersion, [](WireState& w) { w.wire_version = tp::kWireVersion + 1; }},
      {RejectReason::kNonFinite, [](WireState& w) { w.wave[1] = std::nan(""); }},
      {RejectReason::kWaveLimit, [](WireState& w) { w.wave[0] = -1.5e4; }},
      {RejectReason::kNonFinite, [](WireState& w) { w.energy = std::nan(""); }},
      {RejectReason::kEnergyLimit, [](WireState& w) { w.energy = -1.0; }},
  };
  for (const Case& c : cases) {
    WireState bad = good;
    c.spoil(bad);
    const std::uint64_t before = r.p.count(c.why);
    EXPECT_FALSE(r.p.offer(bad, r.t())) << rt::reject_reason_name(c.why);
    EXPECT_EQ(r.p.count(c.why), before + 1) << rt::reject_reason_name(c.why);
  }
  EXPECT_TRUE(r.p.offer(good, r.t())) << "the real sample still passes";
  EXPECT_EQ(r.p.rejected(), 14u) << "other pairs' samples are not counted in the total";
}

// Issue 10: one sample with seq near INT64_MAX locked the follower out for the whole run.
TEST(PeerProtocol, ASeqNearInt64MaxIsRejectedAndLocksNothingOut) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.5);
  WireState forged = s.at_tick(450);
  forged.seq = std::numeric_limits<std::int64_t>::max() - 1;
  EXPECT_FALSE(r.p.offer(forged, r.t()));
  EXPECT_EQ(r.p.count(RejectReason::kSeqWindow), 1u);
  forged.seq = -5;  // and a negative one
  EXPECT_FALSE(r.p.offer(forged, r.t()));
  EXPECT_EQ(r.p.count(RejectReason::kOldSeq), 1u);
  r.run_flowing(s, 2.0);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u);
  EXPECT_EQ(r.p.last_seq(), 1949);
}

TEST(PeerProtocol, TheSeqWindowFollowsElapsedTimePlusTheDelayBound) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.5);  // last accepted: seq 449 at 0.499 s
  // A jump the elapsed time (1 tick), the bound and offset (0.11 s) and the publish
  // lateness (watchdog / 2 = 0.1 s) explain: 111 ticks ahead.
  WireState ok = s.at_tick(449 + 111);
  ok.t_receive_ns = at(0.499 + kH);
  ok.t_send_ns = ok.t_receive_ns - 1'000'000;
  ok.q[0] = s.at_tick(449).q[0];
  EXPECT_TRUE(r.p.offer(ok, 0.5)) << r.p.count(RejectReason::kSeqWindow);
  EXPECT_EQ(r.p.lost(), 110u) << "the gap is counted as lost";
  WireState too_far = ok;
  too_far.seq = ok.seq + 213;  // 1 ms + 0.21 s allow 212
  too_far.t_receive_ns = ok.t_receive_ns + 1'000'000;
  too_far.t_send_ns = too_far.t_receive_ns - 1'000'000;
  EXPECT_FALSE(r.p.offer(too_far, 0.501));
  EXPECT_EQ(r.p.count(RejectReason::kSeqWindow), 1u);
}

// Issue 10: a t_send an hour in the future or past was accepted (delay logged as −3600 s).
TEST(PeerProtocol, TSendOutsideTheDelayAndClockWindowIsRejected) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.5);
  // lag = t_receive − t_send must lie in [−offset, max_delay + offset] = [−10, 110] ms.
  for (const std::int64_t lag : {-std::int64_t{3'600'000'000'000}, std::int64_t{3'600'000'000'000},
                                 -std::int64_t{20'000'000}, std::int64_t{130'000'000}}) {
    WireState w = s.at_tick(450);
    w.t_send_ns = w.t_receive_ns - lag;
    EXPECT_FALSE(r.p.offer(w, r.t())) << lag;
  }
  for (const std::int64_t extreme :
       {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()}) {
    WireState w = s.at_tick(450);
    w.t_send_ns = extreme;  // no overflow in the arithmetic: simply rejected
    EXPECT_FALSE(r.p.offer(w, r.t()));
  }
  EXPECT_EQ(r.p.count(RejectReason::kTimeWindow), 6u);
  // Within the window: 5 ms in the future (clock offset ≤ 10 ms) is fine.
  WireState w = s.at_tick(450);
  w.t_send_ns = w.t_receive_ns + 5'000'000;
  EXPECT_TRUE(r.p.offer(w, r.t()));
}

// Issue 10: a forged next-seq sample with q 2 rad off moved the follower 1.4 rad.
TEST(PeerProtocol, APositionStepFasterThanTheVelocityLimitIsRejected) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.5);
  WireState forged = s.at_tick(450);
  forged.q[1] += 2.0;
  EXPECT_FALSE(r.p.offer(forged, r.t()));
  EXPECT_EQ(r.p.count(RejectReason::kPositionStep), 1u);
  // 100 rad/s over one tick: 0.1 rad. Just inside passes, just outside does not.
  WireState edge = s.at_tick(450);
  edge.q[1] = s.at_tick(449).q[1] + 0.1000001;
  EXPECT_FALSE(r.p.offer(edge, r.t()));
  edge.q[1] = s.at_tick(449).q[1] + 0.0999;
  EXPECT_TRUE(r.p.offer(edge, r.t()));
  // After a gap of 11 ticks the velocity allows 1.1 rad, but no sample moves a joint
  // further than position_step_limit (0.2 rad).
  WireState later = s.at_tick(461);
  later.q[0] += 0.25;
  EXPECT_FALSE(r.p.offer(later, r.t()));
  later.q[0] = s.at_tick(461).q[0] + 0.15;
  EXPECT_TRUE(r.p.offer(later, r.t())) << "more than one tick's 0.1 rad after a gap";
}

// Issue 22: the allowance grew with the sample's own seq gap, up to the whole seq window;
// one forged sample with the session id and a seq 200 ahead moved the received q by
// 1.54 rad in one tick. Now no seq gap buys more than position_step_limit.
TEST(PeerProtocol, APositionStepIsBoundedByAFixedStepWhateverTheSeqGap) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.5);                    // last accepted: seq 449, received at 0.499 s
  WireState forged = s.at_tick(449 + 200);  // inside the seq window (212 ticks here)
  forged.t_receive_ns = at(0.5);
  forged.t_send_ns = at(0.5 - kDelay);
  forged.q[1] += 1.54;
  EXPECT_FALSE(r.p.offer(forged, r.t())) << "1.54 rad: 200 ticks at 100 rad/s would allow 20";
  forged.q[1] = s.at_tick(449).q[1] + 0.2 + 1e-6;
  EXPECT_FALSE(r.p.offer(forged, r.t()));
  EXPECT_EQ(r.p.count(RejectReason::kPositionStep), 2u);
  EXPECT_EQ(r.p.count(RejectReason::kSeqWindow), 0u) << "refused for its step, not its seq";
  r.run_flowing(s, 1.0);
  EXPECT_EQ(r.p.last_seq(), 949) << "the real stream went on";
  EXPECT_EQ(r.p.safe_hold_entries(), 0u);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
}

// A real stream that comes back further away than the step (the peer moved fast during a
// loss burst) is refused until the lock is stale, then re-anchors through safe-hold and the
// ramped re-arm: it is never coupled to at once.
TEST(PeerProtocol, ARealJumpBeyondTheStepReanchorsThroughSafeHold) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 1.0);
  r.run_silent(1.1);  // 100 ms lost
  double t_hold = -1.0;
  while (r.t() < 3.0) {
    const std::int64_t k = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    WireState w = s.at_tick(k);
    w.q[0] += 0.5;  // from now on 0.5 rad away from where it was
    if (r.tick({w}).entered_safe_hold && t_hold < 0.0) t_hold = r.t() - kH;
  }
  EXPECT_GE(r.p.count(RejectReason::kPositionStep), 90u);
  EXPECT_EQ(r.p.resyncs(), 1u);
  EXPECT_EQ(r.p.holds(HoldReason::kWatchdog), 1u);
  EXPECT_NEAR(t_hold, 1.2, 0.002) << "the watchdog time after the last accepted sample";
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0);
}

// Issue 22: a first sample up to velocity_limit·(seq + 1)·h from the configured initial
// state (24 rad at seq 240) was taken for the peer's start and coupled to at once.
TEST(PeerProtocol, AFirstSampleBeyondTheStepFromTheInitialStateIsRampedIn) {
  Receiver r;
  Sender s;
  r.run_silent(0.29);
  ASSERT_EQ(r.p.mode(), tp::kWireStarting);
  WireState first = s.at_tick(240);  // sent at 0.24 s, arrives at 0.29 s: still the start
  first.q[0] += 1.0;
  EXPECT_TRUE(r.tick({first}).entered_safe_hold);
  EXPECT_EQ(r.p.holds(HoldReason::kPeerRunning), 1u);
  EXPECT_DOUBLE_EQ(r.p.coupling(), 0.0);
}

// Issue 22: one follower sample with a finite contact force of 1e5 N drove the leader to
// 28 kN·m. Every force entry is bounded by force_limit (200 N by default).
TEST(PeerProtocol, AForceBeyondTheLimitIsRejectedAndCounted) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 0.5);
  for (const double f : {1e5, -1e5, 200.001, 1e300}) {
    WireState w = s.at_tick(450);
    w.force[0] = f;
    EXPECT_FALSE(r.p.offer(w, r.t())) << f;
  }
  WireState wrench = s.at_tick(450);
  wrench.n_force = 3;
  wrench.force[2] = -250.0;  // every entry, not only the first
  EXPECT_FALSE(r.p.offer(wrench, r.t()));
  EXPECT_EQ(r.p.count(RejectReason::kForceLimit), 5u);
  WireState ok = s.at_tick(450);
  ok.force[0] = -199.9;
  EXPECT_TRUE(r.p.offer(ok, r.t()));
  r.run_flowing(s, 1.0);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u);
  EXPECT_EQ(r.p.last_seq(), 949);
  EXPECT_EQ(r.p.count(RejectReason::kForceLimit), 5u) << "the real samples are within it";
}

TEST(PeerProtocol, WatchdogSafeHoldThenRampedRearmIsContinuous) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 1.0);
  // The sender goes silent: its last sample (seq 949) was accepted at t = 0.999 s; the
  // watchdog fires once more than 0.2 s have passed (the tick at 1.199 or 1.2 s, by rounding).
  double enter_t = -1.0;
  while (r.t() < 1.5 && enter_t < 0.0)
    if (r.tick().entered_safe_hold) enter_t = r.t() - kH;
  EXPECT_NEAR(enter_t, 1.1995, 0.001);
  EXPECT_EQ(r.p.mode(), tp::kWireSafeHold);
  EXPECT_DOUBLE_EQ(r.p.coupling(), 0.0);
  EXPECT_EQ(r.p.holds(HoldReason::kWatchdog), 1u);
  r.run_silent(2.0);
  // Samples flow again from 2.0 s (the sender kept running: seq jumps, same session).
  Sender back = s;
  double rearm_t = -1.0, last_c = 0.0, max_dc = 0.0;
  while (r.t() < 4.0) {
    const std::int64_t sent = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    const PeerProtocol::Step step = r.tick({back.at_tick(sent)});
    if (step.rearm_started) rearm_t = r.t() - kH;
    max_dc = std::max(max_dc, std::fabs(r.p.coupling() - last_c));
    last_c = r.p.coupling();
  }
  EXPECT_NEAR(rearm_t, 2.5005, 0.001) << "re-armed after rearm_time of flowing samples";
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0);
  EXPECT_LE(max_dc, kH / 1.0 + 1e-12) << "the coupling moves by at most h / rearm_ramp a tick";
  EXPECT_EQ(r.p.lost(), 1000u) << "seq 950..1949 never arrived";
  EXPECT_EQ(r.p.safe_hold_entries(), 1u);
  EXPECT_EQ(r.p.sessions(), 1u);
}

// Issue 10: a leader restarted without --start-at starts again at seq 0 and was locked out.
TEST(PeerProtocol, ARestartedSenderIsAcceptedThroughSafeHoldAndTheRearm) {
  Receiver r;
  Sender first, second;
  second.session = 42;
  r.run_flowing(first, 1.0);
  r.run_silent(1.5);  // killed: the watchdog fired at 1.2 s
  ASSERT_EQ(r.p.mode(), tp::kWireSafeHold);
  // Restarted without --start-at: seq from 0 again, on its own time origin.
  bool changed = false;
  for (std::int64_t j = 0; r.t() < 3.5; ++j) {
    WireState w = second.at_tick(j);
    w.t_send_ns = at(r.t() - kDelay);
    w.t_receive_ns = at(r.t());
    changed = r.tick({w}).session_changed || changed;
  }
  EXPECT_TRUE(changed);
  EXPECT_EQ(r.p.sessions(), 2u);
  EXPECT_EQ(r.p.session(), 42u);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged) << "re-armed on the new session";
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0);
  EXPECT_EQ(r.p.count(RejectReason::kOldSeq), 0u) << "seq 0 of a new session is not old";
  EXPECT_EQ(r.p.duplicate_episodes(), 0u);
  EXPECT_EQ(r.p.fault(), rt::kFaultNone);
}

// A restart faster than the watchdog: the new session waits until the old one has been
// silent for the watchdog time, and it is not taken for a duplicate.
TEST(PeerProtocol, AFastRestartIsNotADuplicate) {
  Receiver r;
  Sender old_run, new_run;
  new_run.session = 7;
  r.run_flowing(old_run, 1.0);  // last old sample accepted at 0.999 s
  std::uint64_t other = 0;
  while (r.t() < 2.0) {
    WireState w = new_run.at_tick(static_cast<std::int64_t>(std::llround(r.t() / kH)));
    r.tick({w});
    other = r.p.count(RejectReason::kOtherSession);
  }
  EXPECT_NEAR(static_cast<double>(other), 200.0, 1.0)
      << "rejected while the old session could still be alive";
  EXPECT_EQ(r.p.session(), 7u);
  EXPECT_EQ(r.p.duplicate_episodes(), 0u);
  EXPECT_EQ(r.p.holds(HoldReason::kNewSession) + r.p.holds(HoldReason::kWatchdog), 1u);
}

// Issue 10: a second leader on the same pair made the follower alternate between the two.
TEST(PeerProtocol, ASecondLiveSenderIsADuplicatePeerAndHoldsUntilItIsGone) {
  Receiver r;
  Sender real, intruder;
  intruder.session = 99;
  r.run_flowing(real, 1.0);
  // Both publish from 1.0 s to 2.0 s, interleaved; the intruder's positions are far off.
  while (r.t() < 2.0) {
    const std::int64_t sent = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    WireState bad = intruder.at_tick(sent);
    bad.q[0] += 1.4;
    r.tick({bad, real.at_tick(sent)});
    EXPECT_LT(std::fabs(r.p.last_seq() - sent), 1) << "the lock stays on the first session";
  }
  EXPECT_EQ(r.p.mode(), tp::kWireSafeHold);
  EXPECT_EQ(r.p.fault(), rt::kFaultDuplicatePeer);
  EXPECT_EQ(r.p.holds(HoldReason::kDuplicatePeer), 1u);
  EXPECT_EQ(r.p.duplicate_episodes(), 1u);
  EXPECT_GE(r.p.count(RejectReason::kOtherSession), 999u);
  // The intruder leaves at 2.0 s. The real session's samples up to 2.2 s still come within
  // the watchdog time of the intruder's last one, so the fault lasts until 2.4 s; the re-arm
  // then waits rearm_time (0.5 s) more, and the coupling ramps back in on the real session.
  r.run_flowing(real, 2.35);
  EXPECT_EQ(r.p.fault(), rt::kFaultDuplicatePeer);
  r.run_flowing(real, 2.85);
  EXPECT_EQ(r.p.fault(), rt::kFaultNone);
  EXPECT_EQ(r.p.mode(), tp::kWireSafeHold) << "rearm_time counts from the duplicate's end";
  r.run_flowing(real, 4.5);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0);
  EXPECT_EQ(r.p.session(), real.session);
  EXPECT_EQ(r.p.duplicate_episodes(), 1u);
}

// Issue 22: one sample of a random session (seq = tick, t_send = now: no sniffing needed)
// was taken for a second live leader: safe-hold, fault duplicate_peer, exit 1.
TEST(PeerProtocol, OneStrangerSampleIsRejectedAndNothingElse) {
  Receiver r;
  Sender real, stranger;
  stranger.session = 0x0bad'5eed'0000'0001ULL;
  r.run_flowing(real, 1.0);
  r.tick({stranger.at_tick(1000, 0.0), real.at_tick(950)});
  r.run_flowing(real, 2.0);
  EXPECT_EQ(r.p.count(RejectReason::kOtherSession), 1u);
  EXPECT_EQ(r.p.rejected(), 1u);
  EXPECT_EQ(r.p.duplicate_episodes(), 0u);
  EXPECT_EQ(r.p.fault(), rt::kFaultNone);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
}

// Samples of other sessions that do not show one live sender are rejected, nothing else:
// a fresh session each time, one sample repeated, two samples, samples further apart than
// the watchdog.
TEST(PeerProtocol, StraySamplesAreNoEvidenceOfASecondSender) {
  Receiver r;
  Sender real;
  r.run_flowing(real, 1.0);
  Sender other;
  other.session = 1000;
  while (r.t() < 5.0) {
    const std::int64_t k = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    std::vector<WireState> w{real.at_tick(k)};
    const double t = r.t();
    if (t < 2.0 && r.k % 10 == 0) {  // a stranger trying random session ids
      ++other.session;
      w.push_back(other.at_tick(k));
    } else if (t >= 2.0 && t < 3.0 && r.k % 10 == 0) {  // one sample, replayed
      other.session = 2;
      w.push_back(other.at_tick(1000));
    } else if (t >= 3.0 && t < 3.1 && r.k % 50 == 0) {  // two samples, then silence
      other.session = 3;
      w.push_back(other.at_tick(k + 7));
    } else if (t >= 3.5 && r.k % 250 == 0) {  // one sender, seldom: never live
      other.session = 4;
      w.push_back(other.at_tick(k + 11));
    }
    r.tick(w);
  }
  EXPECT_GT(r.p.count(RejectReason::kOtherSession), 200u);
  EXPECT_EQ(r.p.duplicate_episodes(), 0u);
  EXPECT_EQ(r.p.fault(), rt::kFaultNone);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u);
  EXPECT_EQ(r.p.session(), real.session);
}

// A second sender is live after kLiveSamples samples with rising seq over a quarter of the
// watchdog time; the next sample of the locked session makes it a duplicate peer.
TEST(PeerProtocol, ASecondSenderIsLiveAfterThreeSamplesOverAQuarterOfTheWatchdog) {
  Receiver r;
  Sender real, second;
  second.session = 77;
  r.run_flowing(real, 1.0);
  double t_hold = -1.0;
  while (r.t() < 1.2) {
    const std::int64_t k = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    std::vector<WireState> w;
    if (r.k % 25 == 0) w.push_back(second.at_tick(k));  // 1.0, 1.025, 1.05 s
    w.push_back(real.at_tick(k));
    if (r.tick(w).entered_safe_hold && t_hold < 0.0) t_hold = r.t() - kH;
  }
  EXPECT_NEAR(t_hold, 1.05, 1e-9) << "its third sample, 50 ms after its first";
  EXPECT_EQ(r.p.holds(HoldReason::kDuplicatePeer), 1u);
  EXPECT_EQ(r.p.fault(), rt::kFaultDuplicatePeer);
  EXPECT_EQ(r.p.session(), real.session);
}

TEST(PeerProtocol, APeerThatStopsEndsItsSessionAndARestartNeedsNoWatchdogWait) {
  Receiver r;
  Sender s, next;
  next.session = 5;
  r.run_flowing(s, 1.0);
  WireState last = s.at_tick(950);
  last.mode = tp::kWireStopped;
  const PeerProtocol::Step st = r.tick({last});
  EXPECT_TRUE(st.entered_safe_hold);
  EXPECT_EQ(r.p.holds(HoldReason::kPeerStopped), 1u);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u) << "an announced stop is not a fault";
  EXPECT_TRUE(r.p.peer_stopped());
  EXPECT_EQ(r.p.session(), 0u);
  // A duplicate of the last sample (the channel's duplication) is old, not a new session.
  EXPECT_FALSE(r.p.offer(last, r.t()));
  EXPECT_EQ(r.p.count(RejectReason::kOldSeq), 1u);
  // The next session is taken at once.
  WireState w = next.at_tick(951);
  EXPECT_TRUE(r.p.offer(w, r.t()));
  EXPECT_EQ(r.p.session(), 5u);
  EXPECT_FALSE(r.p.peer_stopped());
}

// Issue 10: a leader with a channel but no follower ran "starting" at coupling 1 to the end.
TEST(PeerProtocol, APeerNeverHeardHoldsAfterTheDelayBoundPlusTheWatchdog) {
  Receiver r;
  double enter_t = -1.0;
  while (r.t() < 1.0 && enter_t < 0.0) {
    if (r.tick().entered_safe_hold) enter_t = r.t() - kH;
    if (enter_t < 0.0) {
      EXPECT_EQ(r.p.mode(), tp::kWireStarting);
    }
  }
  EXPECT_NEAR(enter_t, 0.3005, 0.001) << "max_delay 0.1 + watchdog 0.2";
  EXPECT_EQ(r.p.mode(), tp::kWireSafeHold);
  EXPECT_EQ(r.p.holds(HoldReason::kNoPeer), 1u);
  EXPECT_EQ(r.p.fault(), rt::kFaultNoPeer);
  EXPECT_FALSE(r.p.peer_heard());
  // A peer that turns up late is coupled in through the re-arm; the fault is gone.
  Sender late;
  r.run_flowing(late, 2.0);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_EQ(r.p.fault(), rt::kFaultNone);
}

// A restarted endpoint that finds its peer holding (the peer lost its previous partner) is
// not coupled at once to a state it did not expect: it ramps in like a re-arm.
TEST(PeerProtocol, JoiningAPeerThatHoldsGoesThroughTheRearm) {
  Receiver r;
  Sender holding;
  bool entered = false;
  while (r.t() < 1.0) {
    const std::int64_t sent = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    std::vector<WireState> w;
    if (sent >= 0) {
      w.push_back(holding.at_tick(sent + 5000));  // a peer running for 5 s already
      w.back().mode = tp::kWireSafeHold;
    }
    entered = r.tick(w).entered_safe_hold || entered;
    if (r.t() > 0.052 && r.t() < 0.5) {
      EXPECT_EQ(r.p.mode(), tp::kWireSafeHold);
    }
  }
  EXPECT_TRUE(entered);
  EXPECT_EQ(r.p.holds(HoldReason::kPeerRunning), 1u);
  EXPECT_EQ(r.p.safe_hold_entries(), 0u) << "joining a holding peer is not a fault";
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_NEAR(r.p.coupling(), 1.0 - 0.55, 0.01) << "re-armed at 0.55 s, ramping for 0.45 s";
}

// The first sample is trusted at coupling 1 only if it is the peer's start; a forged first
// sample far from the configured initial state is coupled in through the ramp instead.
TEST(PeerProtocol, AFirstSampleFarFromTheInitialStateIsRampedIn) {
  Receiver r;
  Sender s;
  WireState first = s.at_tick(0);
  first.q[0] += 1.0;
  EXPECT_TRUE(r.tick({first}).entered_safe_hold);
  EXPECT_EQ(r.p.holds(HoldReason::kPeerRunning), 1u);
  EXPECT_DOUBLE_EQ(r.p.coupling(), 0.0);
}

// A stream that ran out of its seq window (the receiver missed a burst while the sender
// caught up) is not shut out for good: once nothing was accepted for the watchdog time the
// lock re-anchors on it, through safe-hold and the re-arm.
TEST(PeerProtocol, AStreamOutsideItsSeqWindowReanchorsAfterTheWatchdog) {
  // Without a shared start (with one, a real sender's seq is never ahead of t0 + k·h and
  // the first-seq check would refuse this stream as forged).
  PeerProtocolConfig c = config();
  c.t0_realtime_ns = 0;
  Receiver r;
  r.p = PeerProtocol(c);
  Sender s;
  r.run_flowing(s, 1.0);
  // From now on the sender's seq is 600 ticks further on than the receiver can explain.
  double engaged_again = -1.0;
  bool left = false;
  while (r.t() < 3.0) {
    const std::int64_t k = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    WireState w = s.at_tick(k);
    w.seq += 600;
    r.tick({w});
    left = left || r.p.mode() == tp::kWireSafeHold;
    if (left && engaged_again < 0.0 && r.p.mode() == tp::kWireEngaged) engaged_again = r.t();
  }
  EXPECT_GE(r.p.count(RejectReason::kSeqWindow), 190u);
  EXPECT_LE(r.p.count(RejectReason::kSeqWindow), 202u);
  EXPECT_EQ(r.p.resyncs(), 1u);
  EXPECT_EQ(r.p.holds(HoldReason::kWatchdog), 1u);
  EXPECT_NEAR(engaged_again, 1.2 + 0.5, 0.01) << "watchdog, then rearm_time";
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0);
}

// A forged seq accepted while the lock was stale (an outage, no shared start to check the
// seq against) costs the real stream the watchdog time, then the lock re-anchors on it.
TEST(PeerProtocol, AForgedSeqAcceptedDuringAnOutageCostsAtMostTheWatchdog) {
  PeerProtocolConfig c = config();
  c.t0_realtime_ns = 0;
  Receiver r;
  r.p = PeerProtocol(c);
  Sender s;
  r.run_flowing(s, 1.0);
  r.run_silent(1.5);
  WireState forged = s.at_tick(1450);
  forged.seq = std::numeric_limits<std::int64_t>::max() - 10;
  EXPECT_TRUE(r.p.offer(forged, r.t())) << "a stale lock re-anchors on any in-window sample";
  r.run_flowing(s, 4.0);
  EXPECT_EQ(r.p.resyncs(), 2u);
  EXPECT_GE(r.p.count(RejectReason::kOldSeq), 150u);
  EXPECT_EQ(r.p.last_seq(), 3949) << "on the real stream again";
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_DOUBLE_EQ(r.p.coupling(), 1.0);
  EXPECT_LT(r.p.lost(), 10'000u) << "a forged jump is not counted as lost";
}

// A stale lock that re-anchors while the mode machine has not yet seen the watchdog expire
// (both happen on the same tick) still goes through safe-hold: the re-anchored sample is not
// fed to the controller at full coupling.
TEST(PeerProtocol, AReanchorAlwaysPassesThroughSafeHold) {
  Receiver r;
  Sender s;
  r.run_flowing(s, 1.0);  // last accepted at 0.999 s
  r.run_silent(1.199);    // the update at 1.198 s: 0.199 s, still engaged
  ASSERT_EQ(r.p.mode(), tp::kWireEngaged);
  r.k = 1201;  // a tick skipped (an overrun): 0.202 s since the last accepted sample
  WireState w = s.at_tick(1151);
  const PeerProtocol::Step st = r.tick({w});
  EXPECT_EQ(r.p.resyncs(), 1u);
  EXPECT_TRUE(st.entered_safe_hold);
  EXPECT_EQ(r.p.mode(), tp::kWireSafeHold);
}

TEST(PeerProtocol, AFirstSeqAheadOfTheSharedStartIsRejected) {
  Receiver r;
  Sender s;
  WireState w = s.at_tick(10);  // arrives at 0.06 s
  w.seq = 100;                  // a tick the sender cannot have reached by then
  EXPECT_FALSE(r.p.offer(w, 0.06));
  EXPECT_EQ(r.p.count(RejectReason::kSeqWindow), 1u);
  w.seq = 60 + 10;  // within the 10 ms clock offset
  EXPECT_TRUE(r.p.offer(w, 0.06));
}

// A forged first session can hold the lock only until it has been silent for the watchdog
// time: one sample cannot lock the real sender out for longer.
TEST(PeerProtocol, AForgedFirstSessionYieldsToTheRealOneAfterTheWatchdog) {
  Receiver r;
  Sender forger, real;
  forger.session = 666;
  WireState f = forger.at_tick(0, 0.0);
  f.seq = 0;
  r.tick({f});
  EXPECT_EQ(r.p.session(), 666u);
  while (r.t() < 1.5) {
    const std::int64_t sent = static_cast<std::int64_t>(std::llround((r.t() - kDelay) / kH));
    r.tick(sent >= 0 ? std::vector<WireState>{real.at_tick(sent)} : std::vector<WireState>{});
  }
  EXPECT_EQ(r.p.session(), real.session);
  EXPECT_EQ(r.p.mode(), tp::kWireEngaged);
  EXPECT_LE(r.p.count(RejectReason::kOtherSession), 200u);
}

TEST(PeerProtocol, UnsynchronizedClocksAreCheckedAgainstTheSessionsFirstLag) {
  PeerProtocolConfig c = config();
  c.clock_sync = false;
  c.t0_realtime_ns = 0;
  PeerProtocol p(c);
  Sender s;
  // The sender's clock is 1 h behind: every lag is +3600 s, and constant.
  const std::int64_t hour = 3'600'000'000'000;
  for (std::int64_t k = 0; k < 100; ++k) {
    WireState w = s.at_tick(k);
    w.t_send_ns -= hour;
    EXPECT_TRUE(p.offer(w, static_cast<double>(k) * kH + kDelay)) << k;
  }
  WireState jump = s.at_tick(100);
  jump.t_send_ns -= hour - 200'000'000;  // the lag moved by 0.2 s > bound + offset
  EXPECT_FALSE(p.offer(jump, 0.15));
  EXPECT_EQ(p.count(RejectReason::kTimeWindow), 1u);
}

TEST(PeerProtocol, ABadConfigurationIsRefused) {
  PeerProtocolConfig c = config();
  c.dof = 0;
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
  c = config();
  c.dof = tp::kMaxJoints + 1;
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
  c = config();
  c.period = 0.0;
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
  c = config();
  c.max_delay = -1.0;
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
  c = config();
  c.watchdog_timeout = std::nan("");
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
  c = config();
  c.position_step_limit = 0.0;
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
  c = config();
  c.force_limit = -1.0;
  EXPECT_THROW(PeerProtocol{c}, teleop::InputError);
}

}  // namespace
