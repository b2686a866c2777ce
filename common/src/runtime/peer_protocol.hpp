#pragma once

// The receive-side protocol of one endpoint towards its peer (docs/runtime.md,
// "Receive-side protocol"): which received samples may reach the controller, and the mode
// machine built on them (starting, engaged, safe-hold with the ramped re-arm). No clock and
// no DDS inside: the tick's run time is passed in, the receive time travels with each
// sample (WireState::t_receive_ns), so every transition can be tested with a fake clock.
//
// A sample is accepted when, in this order:
//   1. it is well formed: this pair, the remote role, the scenario's DOF, finite values,
//      within the joint, velocity and force limits;
//   2. it has a session id (never 0);
//   3. it belongs to the locked session; a sample of another session takes the lock only
//      when none is held (start, or the locked session said "stopped") or the locked one
//      has been silent for the watchdog time (a restarted sender). A second session that
//      is live (kLiveSamples samples with rising seq over at least watchdog_timeout / 4)
//      while the locked one keeps speaking is a duplicate peer; a stray sample of another
//      session is only rejected. A lock with nothing accepted for the watchdog time is stale:
//      the next sample in its time window re-anchors it, whatever its seq, so no sample
//      accepted once can shut the real stream out for longer than that;
//   4. its seq is newer than the last accepted one and not further ahead than the time
//      since the last accepted sample can explain (plus the delay bound, the clock
//      offset and the sender's publish lateness, at most watchdog_timeout / 2);
//   5. its t_send is inside the window the delay bound and the clock-offset bound allow
//      (synchronized clocks: against the receiver's clock; none: against the session's
//      first sample);
//   6. no joint moved further than the velocity limit allows over the seq interval, nor
//      further than position_step_limit, however large the seq interval.
// Everything is sized at construction; offer() and update() never allocate, lock or
// throw, so they run inside the control tick.

#include <array>
#include <cstdint>

#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

/// Why a received sample was not accepted: the keys of <role>.json → "rejected".
enum class RejectReason : int {
  kPair = 0,      // another pair's sample (counted by the link, which drops it early)
  kRole,          // not from the remote role
  kDof,           // n_joints differs from the scenario's, or q/qd/tau lengths disagree
  kNonFinite,     // NaN or ±inf in q, q̇, τ or force
  kJointLimits,   // |q_i| > joint_limit or |q̇_i| > velocity_limit
  kForceLimit,    // |force_i| > force_limit
  kSession,       // session id 0: no sender picks it
  kOtherSession,  // a session other than the locked one while that one is alive
  kOldSeq,        // seq not newer than the last accepted (duplicate, reordered, replayed)
  kSeqWindow,     // seq negative, or further ahead than elapsed time can explain
  kTimeWindow,    // t_send outside the delay bound and clock-offset window
  kPositionStep,  // a joint moved faster than velocity_limit over the seq interval, or
                  // further than position_step_limit
  kWireVersion,   // wire_version is not transport::kWireVersion: built from another tree
  kWaveLimit,     // |wave_i| > wave_limit
  kEnergyLimit,   // energy < 0 or > energy_limit
  kCount
};
const char* reject_reason_name(RejectReason r) noexcept;

/// Why the endpoint entered safe-hold: the keys of <role>.json → "safe_hold".
enum class HoldReason : int {
  kWatchdog = 0,   // no accepted sample for watchdog_timeout
  kNoPeer,         // nothing accepted max_delay + watchdog_timeout after the start
  kDuplicatePeer,  // a second live session for the same (pair, role)
  kNewSession,     // the peer restarted (a new session took the lock)
  kPeerStopped,    // the locked session announced its end (mode "stopped")
  kPeerRunning,    // first heard when the peer was not at its start (see update())
  kCount
};
const char* hold_reason_name(HoldReason r) noexcept;

/// The wire value of ProcessStatus.fault.
enum WireFault : std::uint8_t {
  kFaultNone = 0,
  kFaultDuplicatePeer = 1,
  kFaultNoPeer = 2,
  kFaultCredentialsExpired = 3,  // set by the endpoint (the protocol knows no credentials)
  kFaultDeviceLost = 4,          // set by the endpoint: its external device's state is not valid
};
/// "none", "duplicate_peer", "no_peer", "credentials_expired", "device_lost" (a value of no
/// fault: "none"):
/// the names of the faults in status lines and <role>.json "fault".
const char* fault_name(std::uint8_t f) noexcept;

struct PeerProtocolConfig {
  std::uint32_t pair = 0;
  std::uint8_t remote_role = transport::kWireLeader;
  int dof = 0;
  double period = 1e-3;             // s: h, the sender's tick (its seq counts ticks)
  double joint_limit = 6.283185307179586;  // rad, |q_i|
  double velocity_limit = 100.0;    // rad/s, |q̇_i| and the position step per second
  double position_step_limit = 0.2;  // rad: the most a joint moves from one accepted sample
  double force_limit = 200.0;        // N, |force_i|
  /// |wave_i|, in the unit of √(2b) q̇: ½ wave² is the power it carries (1e4: 5e7 W).
  double wave_limit = 1e4;
  double energy_limit = 1e9;  // J, the sender's cumulative port energy
  double max_delay = 0.0;           // s: the remote data's delay bound (its profile's)
  double max_clock_offset = 0.1;    // s: clock offset and untimed transit tolerated
  bool clock_sync = true;           // t_send is in the receiver's clock (± the offset)
  double watchdog_timeout = 0.2;    // s
  double rearm_time = 0.5;          // s of flowing samples before the ramp starts
  double rearm_ramp = 1.0;          // s of the coupling ramp 0 → 1
  /// CLOCK_REALTIME epoch ns of run time 0 shared with the sender (--start-at), 0 if not:
  /// then a new session's first seq can be checked against elapsed run time.
  std::int64_t t0_realtime_ns = 0;
  /// The remote side's configured initial position (rad, first dof entries): what the
  /// endpoint couples to while starting.
  std::array<double, transport::kMaxJoints> initial_q{};
};

class PeerProtocol {
 public:
  /// A second session is live (a duplicate peer once the locked one speaks again) after
  /// this many samples with rising seq, spread over at least watchdog_timeout / 4.
  static constexpr int kLiveSamples = 3;

  /// What update() did at this tick.
  struct Step {
    bool entered_safe_hold = false;  // latch the hold position, reset the delay estimator
    bool rearm_started = false;      // the coupling ramp began
    bool session_changed = false;    // a new session took the lock since the last update
  };

  /// Throws std::invalid_argument for a config that cannot work (dof outside
  /// 1..kMaxJoints, a non-positive period or limit, a negative time).
  explicit PeerProtocol(const PeerProtocolConfig& c);

  /// One received sample, taken at the tick of run time t (s); s.t_receive_ns is its
  /// arrival (receiver's CLOCK_REALTIME). True if it may reach the controller: it is then
  /// the newest accepted sample. Call for every sample, oldest first.
  bool offer(const transport::WireState& s, double t) noexcept;

  /// The mode machine at the tick of run time t, after this tick's offers:
  ///   starting  → engaged    on the first accepted sample (the watchdog arms) if it is
  ///                          the peer's start: not in safe-hold, seq·h within max_delay +
  ///                          watchdog + offset, q within velocity_limit·(seq + 1)·h and
  ///                          position_step_limit of the configured initial_q. Otherwise (a
  ///                          peer running for a while, one that lost its previous partner, a
  ///                          forgery) the state is not the one coupled to while starting:
  ///                          safe-hold, then the re-arm;
  ///   starting  → safe-hold  nothing accepted by max_delay + watchdog_timeout;
  ///   engaged   → safe-hold  watchdog, duplicate peer, new session, peer stopped;
  ///   safe-hold → engaged    samples of the locked session flowed (no gap longer than the
  ///                          watchdog, no duplicate) for rearm_time; the coupling then
  ///                          ramps from 0 to 1 over rearm_ramp.
  Step update(double t) noexcept;

  std::uint8_t mode() const noexcept { return mode_; }  // transport::WireMode
  /// 1 while starting and engaged after the ramp, 0 in safe-hold, in between while ramping.
  double coupling() const noexcept { return coupling_; }
  /// The current fault (WireFault): a duplicate peer while one is alive, no peer while
  /// none was ever heard after the start-up bound.
  std::uint8_t fault() const noexcept;

  std::uint64_t count(RejectReason r) const noexcept { return rejected_[index(r)]; }
  /// Rejections except other pairs' samples (normal traffic when pairs share a domain).
  std::uint64_t rejected() const noexcept;
  void set_count(RejectReason r, std::uint64_t n) noexcept { rejected_[index(r)] = n; }
  std::uint64_t accepted() const noexcept { return accepted_; }
  /// Sequence numbers of the locked sessions that were never accepted: the gaps between
  /// consecutive accepted samples (lost on the way, or rejected).
  std::uint64_t lost() const noexcept { return lost_; }
  std::uint64_t holds(HoldReason r) const noexcept { return holds_[index(r)]; }
  /// Safe-hold entries for faults: every reason except the peer's own announced stop and
  /// joining a peer that was already running (the orderly end and start of a restart).
  std::uint64_t safe_hold_entries() const noexcept;
  std::uint64_t sessions() const noexcept { return sessions_; }  // sessions locked so far
  /// Stale locks re-anchored on the same session (the real stream after an outage during
  /// which its seq ran out of the window, or after a forged seq was accepted).
  std::uint64_t resyncs() const noexcept { return resyncs_; }
  std::uint64_t duplicate_episodes() const noexcept { return duplicate_episodes_; }
  bool peer_heard() const noexcept { return accepted_ > 0; }
  bool peer_stopped() const noexcept { return stopped_; }  // the last session said "stopped"
  std::uint64_t session() const noexcept { return session_; }  // locked session, 0 if none
  std::int64_t last_seq() const noexcept { return last_seq_; }

 private:
  template <typename E>
  static constexpr std::size_t index(E e) noexcept {
    return static_cast<std::size_t>(e);
  }
  bool reject(RejectReason r) noexcept {
    ++rejected_[index(r)];
    return false;
  }
  bool well_formed(const transport::WireState& s) noexcept;
  bool looks_like_start(const transport::WireState& s) const noexcept;
  // Windows for a session's first sample, and for the following ones.
  bool first_sample_in_window(const transport::WireState& s) noexcept;
  bool next_sample_in_window(const transport::WireState& s) noexcept;
  // The largest seq step since a sample received at last_rx_ns that elapsed time explains.
  double max_seq_step(const transport::WireState& s, std::int64_t last_rx_ns) const noexcept;
  // A sample of another session while the locked one is alive: evidence of a second sender.
  void note_other_session(const transport::WireState& s, double t) noexcept;
  void lock(const transport::WireState& s, double t) noexcept;
  void accept(const transport::WireState& s, double t) noexcept;
  bool duplicate_alive(double t) const noexcept;
  void enter_safe_hold(HoldReason why, Step& step) noexcept;

  PeerProtocolConfig c_;
  std::int64_t window_ns_;       // max_delay + max_clock_offset, ns
  std::int64_t offset_ns_;       // max_clock_offset, ns
  std::int64_t seq_slack_ns_;    // window_ns_ + the sender's publish lateness bound
  std::array<std::uint64_t, static_cast<std::size_t>(RejectReason::kCount)> rejected_{};
  std::array<std::uint64_t, static_cast<std::size_t>(HoldReason::kCount)> holds_{};

  // The locked session (0: none) and its last accepted sample.
  std::uint64_t session_ = 0;
  std::uint64_t ended_session_ = 0;  // said "stopped": its stragglers are old
  std::int64_t last_seq_ = -1;
  std::int64_t last_rx_ns_ = 0;
  std::int64_t base_lag_ns_ = 0;  // clock_sync none: t_receive − t_send of the first sample
  std::array<double, transport::kMaxJoints> last_q_{};
  double last_accept_t_ = -1.0;  // run time of the last accepted sample (s), any session
  double flowing_since_ = -1.0;  // start of the current run of samples without a gap

  // Another session heard while the locked one was alive: the one candidate for a second
  // live sender, and the evidence so far (samples with rising seq, none further apart than
  // the watchdog time).
  struct OtherSession {
    std::uint64_t session = 0;
    std::int64_t last_seq = -1;
    std::int64_t last_rx_ns = 0;
    double first_t = -1.0, last_t = -1.0;  // run times of its first and last sample
    int samples = 0;
  };
  OtherSession other_;
  double other_live_t_ = -1.0;  // last sample of another session that was live
  double duplicate_t_ = -1.0;   // last time both sessions were seen alive together
  bool duplicate_was_alive_ = false;

  bool first_is_start_ = true;  // the first accepted sample looked like the peer's start
  std::uint8_t mode_ = transport::kWireStarting;
  double coupling_ = 1.0;
  double ramp_start_ = -1.0;
  bool session_changed_ = false;  // since the last update
  bool resync_pending_ = false;   // a stale lock re-anchored since the last update
  bool stop_pending_ = false;     // the locked session said "stopped" since the last update
  bool stopped_ = false;
  bool no_peer_ = false;
  std::uint64_t accepted_ = 0, lost_ = 0, sessions_ = 0, duplicate_episodes_ = 0, resyncs_ = 0;
};

}  // namespace teleop::runtime
