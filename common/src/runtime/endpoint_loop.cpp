#include "teleop/runtime/endpoint_loop.hpp"

#include <cmath>
#include <limits>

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
  CsvLogWriter::Row* row = log.begin_row();
  if (row == nullptr) return;  // the writer counts the rows it had no room for
  double* r = row->data();
  int c = 0;
  auto put = [&](const Eigen::VectorXd& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) r[c++] = v[i];
  };
  r[c++] = t;
  put(ep.q());
  put(ep.qd());
  put(remote.sample.q);
  put(ep.tau());
  put(ep.outputs().xi);
  if (ep.role() == Role::kLeader) {
    r[c++] = remote.sample.force;
  } else {
    r[c++] = ep.true_force();
    r[c++] = ep.measured_force();
  }
  r[c++] = remote.measured_delay;
  if (energy != nullptr) {
    r[c++] = energy->e_follower();
    r[c++] = energy->e_leader();
  }
  r[c++] = mode;
  r[c++] = coupling;
  r[c++] = static_cast<double>(remote.echo_seq);
  r[c++] = late_us;
  log.commit();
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

void LiveStatus::publish(const PeerProtocol& p, std::uint8_t fault_now, double t,
                         double coupling_now, double delay_now, double error,
                         long ticks_run) noexcept {
  constexpr auto r = std::memory_order_relaxed;
  mode.store(p.mode(), r);
  fault.store(fault_now, r);
  run_time.store(t, r);
  coupling.store(coupling_now, r);
  delay.store(delay_now, r);
  tracking_error.store(error, r);
  ticks.store(static_cast<std::uint64_t>(ticks_run), r);
  rejected.store(p.rejected(), r);
  safe_holds.store(p.safe_hold_entries(), r);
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
  measure_plant(k_, t);
  receive(t);
  const double coupling = update_modes(t);
  control(t, coupling);
  publish(k_, late_us);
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

// 2. The local state at t_k (and the follower's force sensor): the one read of the plant.
void EndpointLoop::measure_plant(long k, double t) noexcept { p_.plant->measure(k, t, own_); }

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
double EndpointLoop::update_modes(double t) noexcept {
  PeerProtocol& protocol = p_.protocol;
  const PeerProtocol::Step step = protocol.update(t);
  if (step.entered_safe_hold) {
    q_hold_ = p_.plant->q();
    hold_since_ = t;
  }
  fault_ = endpoint_fault(protocol, t, protocol.peer_heard() ? last_heard_ : hold_since_,
                          expired_at_, watchdog_timeout_);
  if (step.entered_safe_hold || step.session_changed) p_.remote.estimator.reset();
  return protocol.coupling();
}

// 4. Held torques: the controller on the held remote state, blended with the safe-hold law
// below full coupling (the controller is frozen in safe-hold).
void EndpointLoop::control(double t, double coupling) noexcept {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (coupling > 0.0)
    p_.plant->control(p_.remote.sample, know_rate_ ? p_.remote_profile->rate(t) : nan,
                      p_.remote.estimator.value());
  if (coupling < 1.0) p_.plant->hold(coupling, q_hold_);
}

// 5. The own sample: the state at t_k, the torque applied from t_k, the echo fields.
void EndpointLoop::publish(long k, double late_us) noexcept {
  const RemoteView& remote = p_.remote;
  tx_.seq = k;
  tx_.mode = p_.protocol.mode();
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

// 6. The log row (to the writer thread's queue) and the live status (to the reporter).
void EndpointLoop::log_and_status(double t, double coupling, double late_us) noexcept {
  const sim::Endpoint& ep = *p_.plant;
  const RemoteView& remote = p_.remote;
  if (p_.energy)
    p_.energy->observe(p_.plant->robot(), ep.q(), ep.qd(), ep.true_force(), remote.sample.q,
                       remote.sample.qd);
  write_log_row(*p_.log, t, ep, remote, p_.energy.get(), p_.protocol.mode(), coupling, late_us);
  if (p_.energy) p_.energy->advance(h_);
  live_.publish(p_.protocol, fault_, t, coupling, remote.measured_delay,
                (ep.q() - remote.sample.q).norm(), ticks_run_);
}

// 7. The plant over [t_k, t_k + h]: the one step of the plant.
void EndpointLoop::integrate_plant(double t) noexcept { p_.plant->integrate(t); }

void EndpointLoop::send_stopped() noexcept {
  tx_.mode = transport::kWireStopped;
  tx_.seq = tx_.seq + 1;  // one after the last tick's
  tx_.t_send_ns = realtime_ns();
  if (!p_.link->publish(tx_)) ++publish_failures_;
}

}  // namespace teleop::runtime
