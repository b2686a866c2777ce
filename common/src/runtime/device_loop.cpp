#include "device_loop.hpp"

#include <cmath>

#include "log_row.hpp"
#include "teleop/runtime/clock.hpp"
#include "teleop/sim/simulation.hpp"

namespace teleop::runtime {

using control::Role;
using transport::DeviceState;

DeviceLoop::DeviceLoop(DeviceParts& parts, const config::Scenario& s, const DeviceRunOptions& o,
                       const TimeOrigin& origin, const std::atomic<bool>& stop)
    : p_(parts),
      stop_(stop),
      origin_(origin),
      h_(s.control_period),
      h_ns_(static_cast<std::int64_t>(std::llround(s.control_period * 1e9))),
      spin_ns_(std::int64_t{o.spin_us} * 1000),
      timeout_ns_(static_cast<std::int64_t>(std::llround(s.device.command_timeout * 1e9))),
      last_k_(std::lround(o.duration / s.control_period)),
      state_every_(std::max(1L, std::lround(0.1 / s.control_period))),
      k_(origin.first_tick),
      effort_(Eigen::VectorXd::Zero(s.dof())) {
  const int n = s.dof();
  own_.resize(n);
  tx_.n_position = tx_.n_velocity = tx_.n_effort = n;
  op_state_.is_homed = true;
}

void DeviceLoop::run() noexcept {
  while (tick(wait_for_deadline())) {
  }
}

std::int64_t DeviceLoop::wait_for_deadline() noexcept {
  return wake_at_deadline(deadline(), spin_ns_);
}

bool DeviceLoop::tick(std::int64_t woke_ns) noexcept {
  const std::int64_t due = deadline();
  const double late_us = static_cast<double>(woke_ns - due) * 1e-3;
  p_.wake_late.add(late_us);
  const double t = static_cast<double>(k_) * h_;
  measure_and_publish(k_, t);
  const std::int64_t now_ns = realtime_ns();
  take_commands(now_ns);
  apply(t, now_ns);
  ticks_run_ = k_ - origin_.first_tick + 1;
  log_row(t, now_ns, late_us);

  if (!(p_.plant->qd().cwiseAbs().maxCoeff() < sim::Simulation::kDivergedVelocity)) {
    diverged_ = true;
    state_ = DeviceState::kFault;
  }
  publish_operating_state(k_, false);
  if (k_ >= last_k_ || diverged_) return false;
  if (stop_.load(std::memory_order_relaxed)) {
    interrupted_ = true;
    return false;
  }
  p_.plant->integrate(t);
  const std::int64_t done = monotonic_ns();
  p_.tick_work.add(static_cast<double>(done - woke_ns) * 1e-3);
  if (done > due + h_ns_) ++overruns_;
  ++k_;
  return true;
}

// The state at t_k with the effort applied up to it; at the follower the sensor's force
// along the environment's line of action n̂, as a vector in the base frame.
void DeviceLoop::measure_and_publish(long k, double t) noexcept {
  sim::Endpoint& plant = *p_.plant;
  plant.measure(k, t, own_);
  const int n = tx_.n_effort;
  tx_.stamp_ns = realtime_ns();
  for (int i = 0; i < n; ++i) {
    const auto j = static_cast<std::size_t>(i);
    tx_.position[j] = own_.q[i];
    tx_.velocity[j] = own_.qd[i];
    tx_.effort[j] = plant.tau()[i];
  }
  if (!p_.link->publish_state(tx_)) ++publish_failures_;
  if (p_.role != Role::kFollower) return;
  wrench_.stamp_ns = tx_.stamp_ns;
  for (int a = 0; a < 3; ++a)
    wrench_.force[static_cast<std::size_t>(a)] = plant.measured_force() * p_.force_direction[a];
  if (!p_.link->publish_wrench(wrench_)) ++publish_failures_;
}

// Every waiting command through the check, oldest first; the newest accepted one is kept.
void DeviceLoop::take_commands(std::int64_t now_ns) noexcept {
  new_command_ = false;
  while (p_.link->take_command(rx_)) {
    ++taken_;
    if (!p_.check.accept(rx_, now_ns)) continue;
    p_.command_latency.record(rx_.t_receive_ns - rx_.stamp_ns);
    for (int i = 0; i < effort_.size(); ++i) effort_[i] = rx_.effort[static_cast<std::size_t>(i)];
    new_command_ = true;
  }
}

// The newest valid command held over the tick while one came within command_timeout; else
// the hold (sim::Endpoint::apply_hold: zero effort but the gravity compensation and, once
// commands had come, the braking hold_damping). CRTK's states: DISABLED before the first command,
// ENABLED while commanded, PAUSED in a hold.
void DeviceLoop::apply(double t, std::int64_t now_ns) noexcept {
  if (new_command_) {
    if (!have_command_) first_command_ = t;
    have_command_ = true;
    last_accept_ns_ = now_ns;
    last_command_t_ = t;
  }
  const bool live = have_command_ && now_ns - last_accept_ns_ <= timeout_ns_;
  if (live && holding_) {
    holding_ = false;
    if (hold_entries_ > 0 && hold_entries_ <= kMaxHolds) holds_[hold_entries_ - 1].to = t;
  } else if (!live && !holding_) {
    enter_hold(t);
  }
  if (holding_) {
    // Braking only once commands stopped; before the first, G(q) alone (teleop sim's model).
    p_.plant->apply_hold(have_command_ ? p_.hold_damping : 0.0);
    ++ticks_held_;
  } else {
    p_.plant->apply_command(effort_);
    ++ticks_commanded_;
  }
  if (state_ != DeviceState::kFault)
    state_ = holding_ ? (have_command_ ? DeviceState::kPaused : DeviceState::kDisabled)
                      : DeviceState::kEnabled;
}

void DeviceLoop::enter_hold(double t) noexcept {
  holding_ = true;
  if (hold_entries_ < kMaxHolds) holds_[hold_entries_] = DeviceHold{t, last_command_t_, -1.0};
  ++hold_entries_;
}

// On a change of state, and every state_every_ ticks (reliable, transient-local: a late
// joiner gets the newest).
void DeviceLoop::publish_operating_state(long k, bool force) noexcept {
  if (!force && op_state_.state == state_ && state_publishes_ > 0 &&
      (k - origin_.first_tick) % state_every_ != 0)
    return;
  op_state_.state = state_;
  op_state_.stamp_ns = realtime_ns();
  if (p_.link->publish_operating_state(op_state_))
    ++state_publishes_;
  else
    ++publish_failures_;
}

void DeviceLoop::log_row(double t, std::int64_t now_ns, double late_us) noexcept {
  LogRow row(*p_.log);
  if (!row.taken()) return;  // the writer counts the rows it had no room for
  const sim::Endpoint& ep = *p_.plant;
  row.put_motion(t, ep);
  row.put(ep.tau());
  row.put(effort_);
  if (p_.role == Role::kFollower) row.put_forces(ep);
  row.put(static_cast<double>(state_));
  row.put(holding_ ? 1.0 : 0.0);
  row.put(have_command_ ? static_cast<double>(now_ns - last_accept_ns_) * 1e-3 : -1.0);
  row.put(late_us);
  row.commit();
}

void DeviceLoop::finish() noexcept {
  if (state_ != DeviceState::kFault) state_ = DeviceState::kDisabled;
  publish_operating_state(k_, true);
}

}  // namespace teleop::runtime
