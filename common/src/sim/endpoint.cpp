#include "teleop/sim/endpoint.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "plant_stepper.hpp"
#include "teleop/util/error.hpp"

namespace teleop::sim {
namespace {
constexpr double kUnlimited = std::numeric_limits<double>::infinity();
}  // namespace

Endpoint::Endpoint(Role role, PlantParts parts, std::unique_ptr<control::Controller> controller,
                   const Vector& q0, double period, int substeps)
    : role_(role),
      parts_(std::move(parts)),
      controller_(std::move(controller)),
      n_(parts_.robot->dof()),
      h_(period),
      substeps_(substeps) {
  if (!controller_) throw InputError("the endpoint needs a controller");
  init(q0, false);
}

Endpoint::Endpoint(Role role, PlantParts parts, const Vector& q0, double period, int substeps)
    : role_(role),
      parts_(std::move(parts)),
      n_(parts_.robot->dof()),
      h_(period),
      substeps_(substeps) {
  init(q0, true);
}

void Endpoint::init(const Vector& q0, bool effort_input) {
  if (q0.size() != n_) throw InputError("q0 does not match the robot's dof");
  if (role_ == Role::kLeader && !parts_.op) throw InputError("the leader needs an operator model");
  if (role_ == Role::kFollower && (!parts_.environment || !parts_.sensor))
    throw InputError("the follower needs an environment and a force sensor");
  const ActuatorLimits& lim = parts_.limits;
  if (lim.torque.size() != 0 && lim.torque.size() != n_)
    throw InputError("the torque limits do not match the robot's dof");
  for (Eigen::Index i = 0; i < lim.torque.size(); ++i)
    if (!(lim.torque[i] > 0.0)) throw InputError("a torque limit is not > 0");
  if (!(lim.force > 0.0)) throw InputError("the force limit is not > 0");
  torque_limited_ = lim.torque.size() == n_ && (lim.torque.array() < kUnlimited).any();
  q_ = q0;
  qd_ = Vector::Zero(n_);
  out_.resize(n_);
  for (Vector* v : {&jt_force_, &tau_tick_, &g_}) *v = Vector::Zero(n_);
  stepper_ = detail::make_plant_stepper(*parts_.robot, parts_.op.get(), parts_.environment.get(),
                                        h_, substeps_, lim.torque, effort_input);
  in_.q = &q_;
  in_.qd = &qd_;
  in_.jt_measured_force = &jt_force_;
  in_.period = h_;
}

void Endpoint::begin_tick() noexcept {
  // A new tick: the last one's saturation is counted.
  counts_.torque_ticks += torque_clipped_ ? 1 : 0;
  counts_.force_ticks += force_clipped_ ? 1 : 0;
  torque_clipped_ = force_clipped_ = false;
}

void Endpoint::measure(long k, double t, StateSample& out) noexcept {
  begin_tick();
  model::RobotModel& robot = *parts_.robot;
  robot.update(q_, qd_);
  if (role_ == Role::kFollower) {
    fe_true_ = parts_.environment->force(robot.ee_position(), robot.ee_velocity());
    fe_meas_ = parts_.sensor->measure(fe_true_);
    out.force = fe_meas_;
  } else {
    out.force = rendered_force_;  // as rendered at the last control step
  }
  fill_sample(k, t, out);
}

void Endpoint::set_measured(long k, double t, const Vector& q, const Vector& qd, double force,
                            StateSample& out) noexcept {
  begin_tick();
  q_ = q;
  qd_ = qd;
  if (role_ == Role::kFollower) {
    fe_true_ = fe_meas_ = force;  // the endpoint knows only what the device's sensor measured
    out.force = fe_meas_;
  } else {
    out.force = rendered_force_;
  }
  fill_sample(k, t, out);
}

void Endpoint::fill_sample(long k, double t, StateSample& out) const noexcept {
  out.seq = k;
  out.t = t;
  out.fls.valid = false;  // until control() hands this tick's memberships over
  out.q = q_;
  out.qd = qd_;
  out.wave.setZero();           // until control() puts this tick's wave in
  out.energy = out_.energy_tx;  // cumulative: the last one until control() updates it
}

void Endpoint::control(const StateSample& remote, double delay_rate_true,
                       double delay_rate_estimated, StateSample* sent) noexcept {
  if (!controller_) return;  // a device
  model::RobotModel& robot = *parts_.robot;
  robot.update(q_, qd_);  // tick state (measure() may have been called for another state)
  // Force terms: the follower compensates its own measured force, the leader renders the
  // follower's measured force as received (docs/controllers.md §1).
  const double f = role_ == Role::kFollower ? fe_meas_ : bounded_remote_force(remote.force);
  const env::Environment* envm = parts_.environment.get();
  const model::Vector3 normal = envm ? envm->direction() : parts_.force_direction;
  robot.jacobian_transpose_times(f * normal, jt_force_);
  in_.q_rx = &remote.q;
  in_.qd_rx = &remote.qd;
  in_.delay_rate_true = delay_rate_true;
  in_.delay_rate_estimated = delay_rate_estimated;
  in_.fls_remote = remote.fls.valid ? &remote.fls : nullptr;
  in_.fls_local_out = sent ? &sent->fls : nullptr;
  in_.wave_rx = &remote.wave;
  in_.energy_rx = remote.energy;
  controller_->compute(in_, out_);
  if (sent) {
    sent->wave = out_.wave_tx;
    sent->energy = out_.energy_tx;
  }
  if (role_ == Role::kLeader)
    rendered_force_ =
        controller_->force_terms_on() ? -controller_->params().force_feedback_gain * f : 0.0;
  robot.gravity(g_);
  set_tick_torque();
}

double Endpoint::bounded_remote_force(double f) noexcept {
  // The leader renders F_h* = −α f (docs/controllers.md §1); its device saturates |F_h*| at
  // limits().force, so the f it renders is scaled back to that.
  const double alpha = controller_->params().force_feedback_gain;
  const double rendered = alpha * f;
  if (!controller_->force_terms_on() || !(std::abs(rendered) > parts_.limits.force)) return f;
  force_clipped_ = true;
  return std::copysign(parts_.limits.force, rendered) / alpha;
}

void Endpoint::set_tick_torque() noexcept {
  tau_tick_ = out_.tau_held - out_.kv * qd_ - out_.kp * q_ + g_;
  if (torque_limited_ && detail::clip_torque(tau_tick_.data(), parts_.limits.torque.data(), n_))
    torque_clipped_ = true;
}

void Endpoint::hold(double coupling, const Vector& q_hold) noexcept {
  if (!controller_) return;  // a device: apply_hold()
  const control::ControllerParams& p = controller_->params();
  const double kv_safe = p.kd + p.B;
  const double kp_safe = role_ == Role::kFollower ? p.kb : 0.0;
  if (coupling <= 0.0) {
    out_.tau_held = kp_safe * q_hold;
    out_.xi.setZero();
    out_.kv = kv_safe;
    out_.kp = kp_safe;
    out_.wave_tx.setZero();  // no power into the channel while holding
    rendered_force_ = 0.0;
  } else if (coupling < 1.0) {
    const double c = coupling;
    out_.tau_held = c * out_.tau_held + ((1.0 - c) * kp_safe) * q_hold;
    out_.xi *= c;
    out_.kv = c * out_.kv + (1.0 - c) * kv_safe;
    out_.kp = c * out_.kp + (1.0 - c) * kp_safe;
    out_.wave_tx *= c;
    rendered_force_ *= c;
  }
  model::RobotModel& robot = *parts_.robot;
  robot.update(q_, qd_);
  robot.gravity(g_);
  set_tick_torque();
}

bool Endpoint::apply_command(const Vector& effort) noexcept {
  if (effort.size() != n_ || !effort.allFinite()) return false;
  tau_tick_ = effort;
  if (torque_limited_ && detail::clip_torque(tau_tick_.data(), parts_.limits.torque.data(), n_))
    torque_clipped_ = true;
  return true;
}

void Endpoint::apply_hold(double damping) noexcept {
  model::RobotModel& robot = *parts_.robot;
  robot.update(q_, qd_);
  robot.gravity(tau_tick_);
  if (damping != 0.0) tau_tick_ -= damping * qd_;
  if (torque_limited_ && detail::clip_torque(tau_tick_.data(), parts_.limits.torque.data(), n_))
    torque_clipped_ = true;
}

detail::PlantStepperInputs Endpoint::plant_inputs() noexcept {
  if (!controller_) return {tau_tick_.data(), 0.0, 0.0, q_.data(), qd_.data()};
  return {out_.tau_held.data(), out_.kv, out_.kp, q_.data(), qd_.data()};
}

void Endpoint::integrate(double t) noexcept {
  const detail::PlantStepperInputs in = plant_inputs();
  stepper_->integrate(t, in.held, in.kv, in.kp, in.q, in.qd);
  if (stepper_->take_saturated()) torque_clipped_ = true;
}

void Endpoint::integrate_pair(Endpoint& a, Endpoint& b, double t) noexcept {
  if (!a.stepper_->integrate_pair(*b.stepper_, t, a.plant_inputs(), b.plant_inputs())) {
    a.integrate(t);
    b.integrate(t);
    return;
  }
  if (a.stepper_->take_saturated()) a.torque_clipped_ = true;
  if (b.stepper_->take_saturated()) b.torque_clipped_ = true;
}

Endpoint::~Endpoint() = default;

}  // namespace teleop::sim
