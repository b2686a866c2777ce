#include "teleop/runtime/endpoint_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "log_row.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/sim/simulation.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

// The fault to report (WireFault) at run time t: the protocol's, except that a peer lost when
// the credentials expired (at expired_at, run time s) is that: in safe-hold after the expiry,
// the peer last heard (or, never heard, the hold entered) no earlier than `grace` s before it
// (a hold of another cause just before the expiry still ends there). The DDS Security plugins
// ended the matches (docs/security.md, "Lifetime and rotation"). A duplicate peer stays that.
std::uint8_t endpoint_fault(const PeerProtocol& p, double t, double lost_at, double expired_at,
                            double grace) noexcept {
  const std::uint8_t f = p.fault();
  if (f != kFaultDuplicatePeer && p.mode() == transport::kWireSafeHold && t >= expired_at &&
      lost_at >= expired_at - grace)
    return kFaultCredentialsExpired;
  return f;
}

// One row of side_columns(), in that order; no allocation (the writer's ring is sized).
void write_log_row(CsvLogWriter& log, double t, const sim::Endpoint& ep, const RemoteView& remote,
                   const sim::EnergyMonitor* energy, std::uint8_t mode, double coupling,
                   double late_us) noexcept {
  LogRow row(log);
  if (!row.taken()) return;  // the writer counts the rows it had no room for
  row.put_motion(t, ep);
  row.put(remote.sample.q);
  row.put(ep.tau());
  row.put(ep.outputs().xi);
  if (ep.role() == Role::kLeader)
    row.put(remote.sample.force);
  else
    row.put_forces(ep);
  row.put(remote.measured_delay);
  if (energy != nullptr) {
    row.put(energy->e_follower());
    row.put(energy->e_leader());
  }
  row.put(mode);
  row.put(coupling);
  row.put(static_cast<double>(remote.echo_seq));
  row.put(late_us);
  row.commit();
}

// Run time (s) at which credentials valid until not_after_s (Unix s; 0 = none) expire.
double expiry_run_time(std::int64_t not_after_s, std::int64_t real_t0) {
  if (not_after_s <= 0) return std::numeric_limits<double>::infinity();
  return static_cast<double>(not_after_s * 1'000'000'000 - real_t0) * 1e-9;
}

}  // namespace

void LiveStatus::fill(transport::StatusReport& r) const noexcept {
  r.mode = mode.load();
  r.fault = fault.load();
  r.run_time_s = run_time.load();
  r.coupling = coupling.load();
  r.measured_delay_s = delay.load();
  r.tracking_error = tracking_error.load();
  r.ticks = ticks.load();
  r.overruns = overruns.load();
  r.rejected = rejected.load();
  r.safe_hold_entries = safe_holds.load();
  r.lost = lost.load();
}

void LiveStatus::publish(const PeerProtocol& p, std::uint8_t mode_now, std::uint8_t fault_now,
                         double t, double coupling_now, double delay_now, double error,
                         long ticks_run, std::uint64_t device_holds) noexcept {
  constexpr auto r = std::memory_order_relaxed;
  mode.store(mode_now, r);
  fault.store(fault_now, r);
  run_time.store(t, r);
  coupling.store(coupling_now, r);
  delay.store(delay_now, r);
  tracking_error.store(error, r);
  ticks.store(static_cast<std::uint64_t>(ticks_run), r);
  rejected.store(p.rejected(), r);
  safe_holds.store(p.safe_hold_entries() + device_holds, r);
  lost.store(p.lost(), r);
}

EndpointLoop::EndpointLoop(EndpointParts& parts, const config::Scenario& s,
                           const EndpointRunOptions& o, const TimeOrigin& origin,
                           const std::atomic<bool>& stop)
    : p_(parts),
      stop_(stop),
      origin_(origin),
      h_(s.control_period),
      h_ns_(static_cast<std::int64_t>(std::llround(s.control_period * 1e9))),
      spin_ns_(std::int64_t{o.spin_us} * 1000),
      phase_ns_(parts.external ? std::llround(s.device.phase * s.control_period * 1e9) : 0),
      state_timeout_ns_(std::llround(s.device.state_timeout * 1e9)),
      last_k_(std::lround(o.duration / s.control_period)),
      watchdog_timeout_(s.runtime.watchdog_timeout),
      know_rate_(o.start_at_ns > 0),
      expired_at_(expiry_run_time(o.credentials_not_after_s, origin.real_t0)),
      k_(origin.first_tick),
      q_hold_(parts.plant->q()) {
  const int n = s.dof();
  own_.resize(n);
  p_.remote.real_t0 = origin.real_t0;
  tx_.pair = o.pair;
  tx_.role = o.role == Role::kLeader ? transport::kWireLeader : transport::kWireFollower;
  tx_.session = new_session_id();
  tx_.n_joints = n;
  tx_.n_force = 1;
  // Until the device's first state: the plant's configured start (sim::Endpoint's q0).
  q_meas_ = parts.plant->q();
  qd_meas_ = parts.plant->qd();
  cmd_.n_effort = n;
  js_out_.n_position = js_out_.n_velocity = js_out_.n_effort = n;
}

void EndpointLoop::run() noexcept {
  while (tick(wait_for_deadline())) {
  }
}

std::int64_t EndpointLoop::wait_for_deadline() noexcept {
  const std::int64_t d = deadline();
  if (spin_ns_ > 0) {
    sleep_until_monotonic(d - spin_ns_);
    while (monotonic_ns() < d) {
    }
  } else {
    sleep_until_monotonic(d);
  }
  return monotonic_ns();
}

bool EndpointLoop::tick(std::int64_t woke_ns) noexcept {
  const std::int64_t due = deadline();
  const double late_us = static_cast<double>(woke_ns - due) * 1e-3;
  p_.wake_late.add(late_us);
  const double t = static_cast<double>(k_) * h_;
  measure_plant(k_, t, origin_.real_t0 + (woke_ns - origin_.mono_t0));
  receive(t);
  const double coupling = update_modes(t);
  control(t, coupling);
  publish(k_, late_us);
  if (p_.external) send_command();
  if (p_.joint_states_every > 0 && k_ % p_.joint_states_every == 0) publish_joint_states(k_);
  ticks_run_ = k_ - origin_.first_tick + 1;
  log_and_status(t, coupling, late_us);

  if (k_ >= last_k_) return false;
  if (!(p_.plant->qd().cwiseAbs().maxCoeff() < sim::Simulation::kDivergedVelocity)) {
    diverged_ = true;
    return false;
  }
  if (stop_.load(std::memory_order_relaxed)) {
    interrupted_ = true;
    return false;
  }
  integrate_plant(t);
  const std::int64_t done = monotonic_ns();
  p_.tick_work.add(static_cast<double>(done - woke_ns) * 1e-3);
  if (done > due + h_ns_) live_.overruns.store(++overruns_, std::memory_order_relaxed);
  ++k_;
  return true;
}

// 2. The local state at t_k (and the follower's force sensor): the one read of the plant,
// or of the external device. now_real: this tick's CLOCK_REALTIME (the stamps' clock).
void EndpointLoop::measure_plant(long k, double t, std::int64_t now_real) noexcept {
  if (p_.external)
    measure_device(k, t, now_real);
  else
    p_.plant->measure(k, t, own_);
}

// 2, external: every waiting state through the check, oldest first; the newest accepted one
// (the follower: with the newest wrench's component along n̂, F̂_e) becomes the tick state.
// Without a new one the last is held; it is fresh while its stamp is within state_timeout.
void EndpointLoop::measure_device(long k, double t, std::int64_t now_real) noexcept {
  new_state_ = false;
  while (p_.device->take_state(js_rx_)) {
    if (p_.device_check.accept(js_rx_, now_real)) {
      js_best_ = js_rx_;
      new_state_ = true;
    }
  }
  bool new_wrench = false;
  while (p_.device->take_wrench(wrench_rx_)) new_wrench = true;
  if (new_wrench) {
    const Eigen::Map<const Eigen::Vector3d> f(wrench_rx_.force.data());
    force_meas_ = f.dot(p_.force_direction);
  }
  if (new_state_) {
    const int n = static_cast<int>(q_meas_.size());
    q_meas_ = Eigen::Map<const Eigen::VectorXd>(js_best_.position.data(), n);
    qd_meas_ = Eigen::Map<const Eigen::VectorXd>(js_best_.velocity.data(), n);
  }
  fresh_ = p_.device_check.accepted() > 0 &&
           now_real - p_.device_check.last_stamp() <= state_timeout_ns_;
  p_.plant->set_measured(k, t, q_meas_, qd_meas_, force_meas_, own_);
}

// 3. Every waiting sample goes through the protocol, oldest first; the newest accepted one
// is held (zero-order hold of the last accepted one otherwise).
void EndpointLoop::receive(double t) noexcept {
  bool got = false;
  while (p_.link->take_next(rx_)) {
    if (p_.protocol.offer(rx_, t)) {
      best_ = rx_;
      got = true;
    }
  }
  if (got) {
    p_.remote.take(best_, t);
    last_heard_ = t;
  }
}

// 4. Modes: watchdog, duplicate peer, restart → safe-hold; flowing again → ramped re-arm.
// The external device's state that is not valid puts the endpoint into safe-hold beside the
// protocol (DeviceGuard): the mode this side announces is safe-hold while either holds, the
// coupling the lower of the two.
double EndpointLoop::update_modes(double t) noexcept {
  PeerProtocol& protocol = p_.protocol;
  const PeerProtocol::Step step = protocol.update(t);
  DeviceGuard& device = p_.device_guard;
  if (p_.external) device.update(fresh_, t);
  const bool held = protocol.mode() == transport::kWireSafeHold || device.holding();
  mode_ = held ? std::uint8_t{transport::kWireSafeHold} : protocol.mode();
  if (held && !held_) {
    q_hold_ = p_.plant->q();
    hold_since_ = t;
  }
  held_ = held;
  fault_ = endpoint_fault(protocol, t, protocol.peer_heard() ? last_heard_ : hold_since_,
                          expired_at_, watchdog_timeout_);
  if (device.holding() && device.lost() && fault_ != kFaultDuplicatePeer) fault_ = kFaultDeviceLost;
  if (step.entered_safe_hold || step.session_changed) p_.remote.estimator.reset();
  return std::min(protocol.coupling(), device.coupling());
}

// 4. Held torques: the controller on the held remote state, blended with the safe-hold law
// below full coupling (the controller is frozen in safe-hold).
void EndpointLoop::control(double t, double coupling) noexcept {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (coupling > 0.0) {
    p_.plant->control(p_.remote.sample, know_rate_ ? p_.remote_profile->rate(t) : nan,
                      p_.remote.estimator.value());
    // NaN (no observer) never compares less: the minimum stays +inf.
    observed_min_ = std::min(observed_min_, p_.plant->outputs().energy_observed);
  }
  if (coupling < 1.0) p_.plant->hold(coupling, q_hold_);
}

// 5. The own sample: the state at t_k, the torque applied from t_k, the echo fields.
void EndpointLoop::publish(long k, double late_us) noexcept {
  const RemoteView& remote = p_.remote;
  tx_.seq = k;
  tx_.mode = mode_;
  for (int i = 0; i < tx_.n_joints; ++i) {
    const auto j = static_cast<std::size_t>(i);
    tx_.q[j] = own_.q[i];
    tx_.qd[j] = own_.qd[i];
    tx_.tau[j] = p_.plant->tau()[i];
    // What the controller sends besides the state: the wave (docs/transport.md, "Wire
    // version").
    tx_.wave[j] = p_.plant->outputs().wave_tx[i];
  }
  tx_.energy = p_.plant->outputs().energy_tx;  // the port energy (TDPA)
  tx_.force[0] = own_.force;
  tx_.echo_seq = remote.echo_seq;
  tx_.echo_t_send_ns = remote.echo_t_send;
  tx_.t_send_ns = realtime_ns();
  tx_.echo_hold_ns = remote.echo_seq >= 0 ? tx_.t_send_ns - remote.echo_t_receive : 0;
  // A tick far behind its deadline (the loop catching up after a stall) is not sent: its
  // state is old news, and a burst of them would run the receivers' seq ahead of the
  // time they can explain (the protocol allows watchdog_timeout / 2 of lateness).
  if (late_us * 1e-6 < 0.5 * watchdog_timeout_) {
    if (!p_.link->publish(tx_)) ++publish_failures_;
  } else {
    ++late_unpublished_;
  }
}

// 5, external: the torque to apply from the device's next tick, for the state of this one
// (header.stamp echoes the state's). Only for a state taken at this tick: without one the
// device holds the last command, and without valid state it holds on its own timeout.
void EndpointLoop::send_command() noexcept {
  if (!new_state_ || !fresh_) return;
  cmd_.stamp_ns = js_best_.stamp_ns;
  const sim::Vector& tau = p_.plant->tau();
  for (int i = 0; i < cmd_.n_effort; ++i) cmd_.effort[static_cast<std::size_t>(i)] = tau[i];
  if (p_.device->send_command(cmd_))
    ++commands_sent_;
  else
    ++command_failures_;
}

// 5. This side's state for ROS 2 tools (sensor_msgs/JointState): q, q̇ and the torque at t_k.
void EndpointLoop::publish_joint_states(long k) noexcept {
  const sim::Endpoint& ep = *p_.plant;
  js_out_.stamp_ns = origin_.real_t0 + k * h_ns_ + phase_ns_;
  for (int i = 0; i < js_out_.n_position; ++i) {
    const auto j = static_cast<std::size_t>(i);
    js_out_.position[j] = own_.q[i];
    js_out_.velocity[j] = own_.qd[i];
    js_out_.effort[j] = ep.tau()[i];
  }
  if (p_.joint_states->publish(js_out_))
    ++joint_states_sent_;
  else
    ++joint_states_failures_;
}

// 6. The log row (to the writer thread's queue) and the live status (to the reporter).
void EndpointLoop::log_and_status(double t, double coupling, double late_us) noexcept {
  const sim::Endpoint& ep = *p_.plant;
  const RemoteView& remote = p_.remote;
  if (p_.energy)
    p_.energy->observe(p_.plant->robot(), ep.q(), ep.qd(), ep.true_force(), remote.sample.q,
                       remote.sample.qd);
  write_log_row(*p_.log, t, ep, remote, p_.energy.get(), mode_, coupling, late_us);
  if (p_.energy) p_.energy->advance(h_);
  live_.publish(p_.protocol, mode_, fault_, t, coupling, remote.measured_delay,
                (ep.q() - remote.sample.q).norm(), ticks_run_, p_.device_guard.entries());
}

// 7. The plant over [t_k, t_k + h]: the one step of the plant (an external device steps its
// own).
void EndpointLoop::integrate_plant(double t) noexcept {
  if (!p_.external) p_.plant->integrate(t);
}

void EndpointLoop::send_stopped() noexcept {
  tx_.mode = transport::kWireStopped;
  tx_.seq = tx_.seq + 1;  // one after the last tick's
  tx_.t_send_ns = realtime_ns();
  if (!p_.link->publish(tx_)) ++publish_failures_;
}

}  // namespace teleop::runtime
