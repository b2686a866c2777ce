#include "peer_protocol.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace teleop::runtime {
namespace {

using transport::WireState;

constexpr double kNsPerS = 1e9;

// a − b, or false when it does not fit in 64 bits (a forged t_send of ±2⁶³).
bool difference(std::int64_t a, std::int64_t b, std::int64_t& out) noexcept {
  return !__builtin_sub_overflow(a, b, &out);
}

std::int64_t to_ns(double s) noexcept {
  // The config reader bounds the times; the clamp only keeps the conversion defined.
  return static_cast<std::int64_t>(std::llround(std::clamp(s, 0.0, 1e9) * kNsPerS));
}

}  // namespace

const char* reject_reason_name(RejectReason r) noexcept {
  switch (r) {
    case RejectReason::kPair:
      return "pair";
    case RejectReason::kRole:
      return "role";
    case RejectReason::kDof:
      return "dof";
    case RejectReason::kNonFinite:
      return "non_finite";
    case RejectReason::kJointLimits:
      return "joint_limits";
    case RejectReason::kForceLimit:
      return "force_limit";
    case RejectReason::kSession:
      return "session";
    case RejectReason::kOtherSession:
      return "other_session";
    case RejectReason::kOldSeq:
      return "old_seq";
    case RejectReason::kSeqWindow:
      return "seq_window";
    case RejectReason::kTimeWindow:
      return "time_window";
    case RejectReason::kPositionStep:
      return "position_step";
    case RejectReason::kWireVersion:
      return "wire_version";
    case RejectReason::kWaveLimit:
      return "wave_limit";
    case RejectReason::kEnergyLimit:
      return "energy_limit";
    case RejectReason::kCount:
      break;
  }
  return "?";
}

const char* hold_reason_name(HoldReason r) noexcept {
  switch (r) {
    case HoldReason::kWatchdog:
      return "watchdog";
    case HoldReason::kNoPeer:
      return "no_peer";
    case HoldReason::kDuplicatePeer:
      return "duplicate_peer";
    case HoldReason::kNewSession:
      return "new_session";
    case HoldReason::kPeerStopped:
      return "peer_stopped";
    case HoldReason::kPeerRunning:
      return "peer_running";
    case HoldReason::kCount:
      break;
  }
  return "?";
}

const char* fault_name(std::uint8_t f) noexcept {
  switch (f) {
    case kFaultDuplicatePeer:
      return "duplicate_peer";
    case kFaultNoPeer:
      return "no_peer";
    case kFaultCredentialsExpired:
      return "credentials_expired";
    case kFaultDeviceLost:
      return "device_lost";
    default:
      return "none";
  }
}

PeerProtocol::PeerProtocol(const PeerProtocolConfig& c)
    : c_(c),
      window_ns_(to_ns(c.max_delay + c.max_clock_offset)),
      offset_ns_(to_ns(c.max_clock_offset)),
      seq_slack_ns_(to_ns(c.max_delay + c.max_clock_offset + 0.5 * c.watchdog_timeout)) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (c.dof < 1 || c.dof > transport::kMaxJoints)
    throw std::invalid_argument("PeerProtocol: dof " + std::to_string(c.dof) + " not in 1.." +
                                std::to_string(transport::kMaxJoints));
  if (!positive(c.period) || !positive(c.joint_limit) || !positive(c.velocity_limit) ||
      !positive(c.position_step_limit) || !positive(c.force_limit) || !positive(c.wave_limit) ||
      !positive(c.energy_limit) || !positive(c.watchdog_timeout))
    throw std::invalid_argument(
        "PeerProtocol: period, limits and watchdog_timeout must be positive");
  if (!non_negative(c.max_delay) || !non_negative(c.max_clock_offset) ||
      !non_negative(c.rearm_time) || !non_negative(c.rearm_ramp))
    throw std::invalid_argument("PeerProtocol: delays and re-arm times must be >= 0");
}

bool PeerProtocol::well_formed(const WireState& s) noexcept {
  if (s.pair != c_.pair) return reject(RejectReason::kPair);
  if (s.wire_version != transport::kWireVersion) return reject(RejectReason::kWireVersion);
  if (s.role != c_.remote_role) return reject(RejectReason::kRole);
  if (s.n_joints != c_.dof || s.n_force < 0 || s.n_force > transport::kMaxForce)
    return reject(RejectReason::kDof);
  for (int i = 0; i < c_.dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (!std::isfinite(s.q[j]) || !std::isfinite(s.qd[j]) || !std::isfinite(s.tau[j]) ||
        !std::isfinite(s.wave[j]))
      return reject(RejectReason::kNonFinite);
  }
  for (int i = 0; i < s.n_force; ++i)
    if (!std::isfinite(s.force[static_cast<std::size_t>(i)]))
      return reject(RejectReason::kNonFinite);
  for (int i = 0; i < c_.dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (std::fabs(s.q[j]) > c_.joint_limit || std::fabs(s.qd[j]) > c_.velocity_limit)
      return reject(RejectReason::kJointLimits);
  }
  for (int i = 0; i < s.n_force; ++i)
    if (std::fabs(s.force[static_cast<std::size_t>(i)]) > c_.force_limit)
      return reject(RejectReason::kForceLimit);
  for (int i = 0; i < c_.dof; ++i)
    if (std::fabs(s.wave[static_cast<std::size_t>(i)]) > c_.wave_limit)
      return reject(RejectReason::kWaveLimit);
  if (!std::isfinite(s.energy)) return reject(RejectReason::kNonFinite);
  if (s.energy < 0.0 || s.energy > c_.energy_limit) return reject(RejectReason::kEnergyLimit);
  return true;
}

bool PeerProtocol::first_sample_in_window(const WireState& s) noexcept {
  if (s.seq < 0) return reject(RejectReason::kSeqWindow);
  std::int64_t lag = 0;  // t_receive − t_send: the delay, plus the clocks' offset
  if (!difference(s.t_receive_ns, s.t_send_ns, lag)) return reject(RejectReason::kTimeWindow);
  if (c_.clock_sync) {
    if (lag < -offset_ns_ || lag > window_ns_) return reject(RejectReason::kTimeWindow);
    // With one run-time origin the sender's tick k starts at t0 + k·h at the earliest, and
    // the sample was sent before it arrived: seq ≤ (t_receive − t0 + offset)/h + 1.
    std::int64_t since_t0 = 0;
    if (c_.t0_realtime_ns > 0) {
      if (!difference(s.t_receive_ns, c_.t0_realtime_ns, since_t0))
        return reject(RejectReason::kTimeWindow);
      const double max_seq =
          std::floor(static_cast<double>(since_t0 + offset_ns_) / kNsPerS / c_.period) + 1.0;
      if (static_cast<double>(s.seq) > max_seq) return reject(RejectReason::kSeqWindow);
    }
  }
  return true;
}

double PeerProtocol::max_seq_step(const WireState& s, std::int64_t last_rx_ns) const noexcept {
  std::int64_t elapsed = 0;
  if (!difference(s.t_receive_ns, last_rx_ns, elapsed)) elapsed = 0;
  elapsed = std::max<std::int64_t>(elapsed, 0);  // the receiver's clock stepped back
  return std::floor((static_cast<double>(elapsed) + static_cast<double>(seq_slack_ns_)) /
                    kNsPerS / c_.period) +
         1.0;
}

bool PeerProtocol::next_sample_in_window(const WireState& s) noexcept {
  if (s.seq <= last_seq_) return reject(RejectReason::kOldSeq);
  // Since the last accepted sample the sender ran for the receiver's elapsed time, plus
  // at most the delay bound (a delay that shrank), the offset and the lateness the last
  // sample may have been published with (a sender publishes only ticks less than
  // watchdog_timeout / 2 late): its seq cannot be further ahead than that. last_seq_ >= 0
  // here, so no overflow.
  const std::int64_t seq_step = s.seq - last_seq_;
  if (static_cast<double>(seq_step) > max_seq_step(s, last_rx_ns_))
    return reject(RejectReason::kSeqWindow);

  std::int64_t lag = 0;
  if (!difference(s.t_receive_ns, s.t_send_ns, lag)) return reject(RejectReason::kTimeWindow);
  if (c_.clock_sync) {
    if (lag < -offset_ns_ || lag > window_ns_) return reject(RejectReason::kTimeWindow);
  } else {
    // Unsynchronized clocks: the offset is unknown but constant; the lag may move by the
    // delay bound (plus the tolerance) around the session's first sample's.
    std::int64_t drift = 0;
    if (!difference(lag, base_lag_ns_, drift) || drift > window_ns_ || drift < -window_ns_)
      return reject(RejectReason::kTimeWindow);
  }

  // No joint faster than the velocity limit over the seq interval, and never further than
  // the fixed step: the seq interval is the sender's word, up to the whole seq window (the
  // 1e-9 absorbs rounding of a sample that moved exactly at the limit).
  const double max_move = std::min(c_.velocity_limit * static_cast<double>(seq_step) * c_.period,
                                   c_.position_step_limit) +
                          1e-9;
  for (int i = 0; i < c_.dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (std::fabs(s.q[j] - last_q_[j]) > max_move) return reject(RejectReason::kPositionStep);
  }
  return true;
}

bool PeerProtocol::looks_like_start(const WireState& s) const noexcept {
  if (s.mode == transport::kWireSafeHold || s.mode == transport::kWireStopped) return false;
  const double sent_at = static_cast<double>(s.seq) * c_.period;  // the peer's run time
  if (!(sent_at <= c_.max_delay + c_.watchdog_timeout + c_.max_clock_offset)) return false;
  const double reach = std::min(c_.velocity_limit * static_cast<double>(s.seq + 1) * c_.period,
                                c_.position_step_limit) +
                       1e-9;
  for (int i = 0; i < c_.dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (std::fabs(s.q[j] - c_.initial_q[j]) > reach) return false;
  }
  return true;
}

void PeerProtocol::lock(const WireState& s, double t) noexcept {
  session_changed_ = session_changed_ || sessions_ > 0;
  ++sessions_;
  session_ = s.session;
  // The lag was computed without overflow by first_sample_in_window.
  base_lag_ns_ = s.t_receive_ns - s.t_send_ns;
  flowing_since_ = t;
  other_ = OtherSession{};
  other_live_t_ = -1.0;
  duplicate_t_ = -1.0;
  stopped_ = false;
}

void PeerProtocol::accept(const WireState& s, double t) noexcept {
  last_seq_ = s.seq;
  last_rx_ns_ = s.t_receive_ns;
  for (int i = 0; i < c_.dof; ++i)
    last_q_[static_cast<std::size_t>(i)] = s.q[static_cast<std::size_t>(i)];
  // Samples "flow" while no gap is longer than the watchdog timeout.
  if (last_accept_t_ < 0.0 || t - last_accept_t_ > c_.watchdog_timeout) flowing_since_ = t;
  last_accept_t_ = t;
  if (accepted_ == 0) first_is_start_ = looks_like_start(s);
  ++accepted_;
  if (s.mode == transport::kWireStopped) {
    // The sender's orderly end: a restart needs no watchdog wait, and this session's
    // stragglers (a duplicated last sample) are old.
    ended_session_ = session_;
    session_ = 0;
    stop_pending_ = true;
    stopped_ = true;
  }
}

bool PeerProtocol::offer(const WireState& s, double t) noexcept {
  if (!well_formed(s)) return false;
  if (s.session == 0) return reject(RejectReason::kSession);
  if (s.session == ended_session_) return reject(RejectReason::kOldSeq);
  const bool locked_alive = session_ != 0 && t - last_accept_t_ <= c_.watchdog_timeout;
  if (s.session != session_ || !locked_alive) {
    if (!first_sample_in_window(s)) return false;
    if (locked_alive) {
      note_other_session(s, t);
      return reject(RejectReason::kOtherSession);
    }
    if (s.session == session_) {
      // A stale lock re-anchored on its own session: whatever was accepted last (a seq the
      // real stream can no longer reach, a stream that fell out of the window) no longer
      // holds it back. The endpoint is in safe-hold by now (watchdog) and re-arms.
      // Its gap counts as lost only if the elapsed time explains it (not a forged seq).
      ++resyncs_;
      if (s.seq > last_seq_ &&
          static_cast<double>(s.seq - last_seq_) <= max_seq_step(s, last_rx_ns_))
        lost_ += static_cast<std::uint64_t>(s.seq - last_seq_ - 1);
      flowing_since_ = t;
      resync_pending_ = true;
    } else {
      lock(s, t);
    }
    accept(s, t);
    return true;
  }
  if (!next_sample_in_window(s)) return false;
  lost_ += static_cast<std::uint64_t>(s.seq - last_seq_ - 1);
  // The locked session speaks after a live other one did, both within the watchdog time:
  // two live senders, not a restart.
  if (other_live_t_ >= 0.0 && t - other_live_t_ <= c_.watchdog_timeout) duplicate_t_ = t;
  accept(s, t);
  return true;
}

void PeerProtocol::note_other_session(const WireState& s, double t) noexcept {
  // The same sender again: its session, no gap longer than the watchdog, and a newer seq its
  // own elapsed time explains; a seq not newer (the channel's duplicate, a replay) adds
  // nothing. Anything else starts the evidence afresh (a stray sample, a stranger trying
  // random sessions, a seq jump).
  const bool same = s.session == other_.session && t - other_.last_t <= c_.watchdog_timeout;
  if (same && s.seq <= other_.last_seq) return;
  const bool continues =
      same && static_cast<double>(s.seq - other_.last_seq) <= max_seq_step(s, other_.last_rx_ns);
  if (!continues) {
    other_ = OtherSession{};
    other_.session = s.session;
    other_.first_t = t;
  }
  other_.last_seq = s.seq;
  other_.last_rx_ns = s.t_receive_ns;
  other_.last_t = t;
  ++other_.samples;
  if (other_.samples >= kLiveSamples && t - other_.first_t >= 0.25 * c_.watchdog_timeout)
    other_live_t_ = t;
}

bool PeerProtocol::duplicate_alive(double t) const noexcept {
  return duplicate_t_ >= 0.0 && t - duplicate_t_ <= c_.watchdog_timeout;
}

void PeerProtocol::enter_safe_hold(HoldReason why, Step& step) noexcept {
  mode_ = transport::kWireSafeHold;
  coupling_ = 0.0;
  ramp_start_ = -1.0;
  ++holds_[index(why)];
  step.entered_safe_hold = true;
}

PeerProtocol::Step PeerProtocol::update(double t) noexcept {
  Step step;
  step.session_changed = session_changed_;
  const bool duplicate = duplicate_alive(t);
  if (duplicate && !duplicate_was_alive_) ++duplicate_episodes_;
  duplicate_was_alive_ = duplicate;

  if (mode_ == transport::kWireStarting) {
    if (accepted_ > 0 && !first_is_start_) {
      // Not the peer's start: its state is not the configured initial state we coupled
      // to while starting; ramp in.
      enter_safe_hold(HoldReason::kPeerRunning, step);
    } else if (accepted_ > 0) {
      mode_ = transport::kWireEngaged;  // the watchdog is armed from here on
    } else if (t > c_.max_delay + c_.watchdog_timeout) {
      no_peer_ = true;
      enter_safe_hold(HoldReason::kNoPeer, step);
    }
  }
  if (mode_ == transport::kWireEngaged) {
    if (duplicate)
      enter_safe_hold(HoldReason::kDuplicatePeer, step);
    else if (stop_pending_)
      enter_safe_hold(HoldReason::kPeerStopped, step);
    else if (session_changed_)
      enter_safe_hold(HoldReason::kNewSession, step);
    else if (resync_pending_ || t - last_accept_t_ > c_.watchdog_timeout)
      enter_safe_hold(HoldReason::kWatchdog, step);  // a re-anchor means the same: silence
  } else if (mode_ == transport::kWireSafeHold && !step.entered_safe_hold) {
    if (duplicate) {
      flowing_since_ = t;  // the re-arm waits rearm_time after the duplicate is gone
    } else if (session_ != 0 && t - last_accept_t_ <= c_.watchdog_timeout &&
               flowing_since_ >= 0.0 && t - flowing_since_ >= c_.rearm_time) {
      mode_ = transport::kWireEngaged;
      ramp_start_ = t;
      step.rearm_started = true;
    }
  }
  if (mode_ == transport::kWireEngaged && ramp_start_ >= 0.0) {
    coupling_ = c_.rearm_ramp > 0.0 ? std::min(1.0, (t - ramp_start_) / c_.rearm_ramp) : 1.0;
    if (coupling_ >= 1.0) ramp_start_ = -1.0;
  }
  session_changed_ = false;
  stop_pending_ = false;
  resync_pending_ = false;
  return step;
}

std::uint8_t PeerProtocol::fault() const noexcept {
  if (duplicate_was_alive_) return kFaultDuplicatePeer;
  if (no_peer_ && accepted_ == 0) return kFaultNoPeer;
  return kFaultNone;
}

std::uint64_t PeerProtocol::rejected() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t r = 1; r < rejected_.size(); ++r) n += rejected_[r];
  return n;
}

std::uint64_t PeerProtocol::safe_hold_entries() const noexcept {
  std::uint64_t n = 0;
  for (std::size_t r = 0; r < holds_.size(); ++r)
    if (r != index(HoldReason::kPeerStopped) && r != index(HoldReason::kPeerRunning))
      n += holds_[r];
  return n;
}

}  // namespace teleop::runtime
