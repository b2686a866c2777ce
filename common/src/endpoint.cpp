#include "teleop/sim/endpoint.hpp"

#include <stdexcept>

namespace teleop::sim {

Endpoint::Endpoint(Role role, PlantParts parts, std::unique_ptr<control::Controller> controller,
                   const Vector& q0, double period, int substeps)
    : role_(role),
      parts_(std::move(parts)),
      controller_(std::move(controller)),
      n_(parts_.robot->dof()),
      h_(period),
      substeps_(substeps) {
  if (q0.size() != n_) throw std::invalid_argument("q0 does not match the robot's dof");
  if (role == Role::kLeader && !parts_.op)
    throw std::invalid_argument("the leader needs an operator model");
  if (role == Role::kFollower && (!parts_.environment || !parts_.sensor))
    throw std::invalid_argument("the follower needs an environment and a force sensor");
  q_ = q0;
  qd_ = Vector::Zero(n_);
  out_.resize(n_);
  for (Vector* v : {&jt_force_, &tau_tick_, &g_, &tau_, &tau_ext_, &k1q_, &k1v_, &k2q_, &k2v_,
                    &k3q_, &k3v_, &k4q_, &k4v_, &qs_, &vs_})
    *v = Vector::Zero(n_);
  in_.q = &q_;
  in_.qd = &qd_;
  in_.jt_measured_force = &jt_force_;
  in_.period = h_;
}

void Endpoint::measure(long k, double t, StateSample& out) noexcept {
  model::RobotModel& robot = *parts_.robot;
  robot.update(q_, qd_);
  if (role_ == Role::kFollower) {
    fe_true_ = parts_.environment->force(robot.ee_position(), robot.ee_velocity());
    fe_meas_ = parts_.sensor->measure(fe_true_);
    out.force = fe_meas_;
  } else {
    out.force = rendered_force_;  // as rendered at the last control step
  }
  out.seq = k;
  out.t = t;
  out.q = q_;
  out.qd = qd_;
}

void Endpoint::control(const StateSample& remote, double delay_rate_true,
                       double delay_rate_estimated) noexcept {
  model::RobotModel& robot = *parts_.robot;
  robot.update(q_, qd_);  // tick state (measure() may have been called for another state)
  // Force terms: the follower compensates its own measured force, the leader renders the
  // follower's measured force as received (control.md §4).
  const double f = role_ == Role::kFollower ? fe_meas_ : remote.force;
  const env::Environment* envm = parts_.environment.get();
  const model::Vector2 normal = envm ? envm->direction() : model::Vector2::UnitX();
  robot.jacobian_transpose_times(f * normal, jt_force_);
  in_.q_rx = &remote.q;
  in_.qd_rx = &remote.qd;
  in_.delay_rate_true = delay_rate_true;
  in_.delay_rate_estimated = delay_rate_estimated;
  controller_->compute(in_, out_);
  if (role_ == Role::kLeader)
    rendered_force_ =
        controller_->force_terms_on() ? -controller_->params().force_feedback_gain * f : 0.0;
  robot.gravity(g_);
  tau_tick_ = out_.tau_held - out_.kv * qd_ - out_.kp * q_ + g_;
}

void Endpoint::acceleration(double t, const Vector& q, const Vector& qd, Vector& qdd) noexcept {
  model::RobotModel& robot = *parts_.robot;
  robot.update(q, qd);
  robot.gravity(g_);
  tau_ = out_.tau_held - out_.kv * qd - out_.kp * q + g_;
  if (role_ == Role::kLeader) {
    parts_.op->torque(t, q, qd, tau_ext_);  // τ_h
  } else {
    const double fe = parts_.environment->force(robot.ee_position(), robot.ee_velocity());
    robot.jacobian_transpose_times(-fe * parts_.environment->direction(), tau_ext_);  // −J_fᵀF_e
  }
  tau_ += tau_ext_;
  robot.forward_dynamics(tau_, qdd);
}

void Endpoint::integrate(double t) noexcept {
  const double dt = h_ / substeps_;
  for (int s = 0; s < substeps_; ++s) {
    const double ts = t + s * dt;
    k1q_ = qd_;
    acceleration(ts, q_, qd_, k1v_);
    qs_ = q_ + (0.5 * dt) * k1q_;
    vs_ = qd_ + (0.5 * dt) * k1v_;
    k2q_ = vs_;
    acceleration(ts + 0.5 * dt, qs_, vs_, k2v_);
    qs_ = q_ + (0.5 * dt) * k2q_;
    vs_ = qd_ + (0.5 * dt) * k2v_;
    k3q_ = vs_;
    acceleration(ts + 0.5 * dt, qs_, vs_, k3v_);
    qs_ = q_ + dt * k3q_;
    vs_ = qd_ + dt * k3v_;
    k4q_ = vs_;
    acceleration(ts + dt, qs_, vs_, k4v_);
    q_ += (dt / 6.0) * (k1q_ + 2.0 * k2q_ + 2.0 * k3q_ + k4q_);
    qd_ += (dt / 6.0) * (k1v_ + 2.0 * k2v_ + 2.0 * k3v_ + k4v_);
  }
}

}  // namespace teleop::sim
