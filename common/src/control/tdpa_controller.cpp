#include "teleop/control/tdpa_controller.hpp"

#include <algorithm>

#include "teleop/util/error.hpp"

namespace teleop::control {

TdpaController::TdpaController(int dof, const ControllerParams& common, bool controlled)
    : p_(common), controlled_(controlled) {
  if (dof < 1) throw InputError("tdpa controller: dof must be >= 1");
  force_ = Vector::Zero(dof);
}

void TdpaController::compute(const ControlInputs& in, ControlOutputs& out) noexcept {
  const Vector& q = *in.q;
  const Vector& qd = *in.qd;
  const double h = in.period;
  force_ = p_.kd * (*in.qd_rx - qd) + p_.kb * (*in.q_rx - q);
  const double power = force_.dot(qd);  // W, from the channel into the robot
  const double v2 = qd.squaredNorm();
  // The observer if this tick's power went through unchanged.
  const double w = in.energy_rx - (e_out_ + h * std::max(power, 0.0));
  alpha_ = controlled_ && w < 0.0 && v2 > 0.0 ? -w / (h * v2) : 0.0;
  const double p_after = power - alpha_ * v2;
  e_out_ += h * std::max(p_after, 0.0);
  e_in_ += h * std::max(-p_after, 0.0);
  observed_ = in.energy_rx - e_out_;
  // τ = k_d q̇_j^d + k_b q_j^d − α q̇ (held) − (k_d + B) q̇ − k_b q (local) + G(q).
  out.tau_held = p_.kd * *in.qd_rx + p_.kb * *in.q_rx - alpha_ * qd;
  out.kv = p_.kd + p_.B;
  out.kp = p_.kb;
  out.xi.setZero();
  out.eta = 1.0;
  out.energy_tx = e_in_;
  out.energy_observed = observed_;
}

}  // namespace teleop::control
