#include "teleop/control/controller.hpp"

#include <cmath>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::control {

const char* role_name(Role r) { return r == Role::kLeader ? "leader" : "follower"; }

const std::vector<ControllerType>& all_controller_types() {
  static const std::vector<ControllerType> k{ControllerType::kPD, ControllerType::kPdD,
                                             ControllerType::kPdDGamma, ControllerType::kPdDE,
                                             ControllerType::kAfpdD};
  return k;
}

const char* controller_type_name(ControllerType t) {
  switch (t) {
    case ControllerType::kPD:
      return "p_d";
    case ControllerType::kPdD:
      return "pd_d";
    case ControllerType::kPdDGamma:
      return "pd_d_gamma";
    case ControllerType::kPdDE:
      return "pd_d_e";
    case ControllerType::kAfpdD:
      return "afpd_d";
  }
  return "?";
}

std::optional<ControllerType> parse_controller_type(const std::string& name) {
  for (ControllerType t : all_controller_types())
    if (name == controller_type_name(t)) return t;
  return std::nullopt;
}

PddController::PddController(Role role, int dof, const ControllerParams& p)
    : role_(role), dof_(dof), p_(p), error_(Vector::Zero(dof)) {
  if (dof < 1) throw InputError("controller needs dof >= 1");
  // docs/controllers.md §2 table.
  const bool table_force = p.type == ControllerType::kPdDE || p.type == ControllerType::kAfpdD;
  switch (p.type) {
    case ControllerType::kPD:
      kd_ = 0.0, eta_source_ = EtaSource::kUnity;
      break;
    case ControllerType::kPdD:
      kd_ = p.kd, eta_source_ = EtaSource::kUnity;
      break;
    case ControllerType::kPdDGamma:
      kd_ = p.kd, eta_source_ = EtaSource::kGamma;
      break;
    case ControllerType::kPdDE:
    case ControllerType::kAfpdD:
      kd_ = p.kd;
      eta_source_ = p.eta_mode == EtaMode::kConstant ? EtaSource::kConfigConstant
                                                     : EtaSource::kConfigEstimated;
      break;
  }
  force_on_ = p.force_terms == ForceTerms::kAuto ? table_force : p.force_terms == ForceTerms::kOn;
  force_gain_ = role == Role::kFollower ? 1.0 : -p.force_feedback_gain;
  if (p.type == ControllerType::kAfpdD) fls_.emplace(dof, p.fls);
}

double PddController::eta(const ControlInputs& in) const noexcept {
  switch (eta_source_) {
    case EtaSource::kUnity:
      return 1.0;
    case EtaSource::kGamma: {
      // γ = sqrt(1 − ḋ) (paper eq. 7); ḋ ≥ 1 has no real γ, the factor goes to 0.
      const double r =
          std::isfinite(in.delay_rate_true) ? in.delay_rate_true : in.delay_rate_estimated;
      return std::sqrt(std::max(0.0, 1.0 - r));
    }
    case EtaSource::kConfigConstant:
      return p_.eta_value;
    case EtaSource::kConfigEstimated: {
      const double r = std::clamp(in.delay_rate_estimated, -p_.eta_mu, p_.eta_mu);
      return std::sqrt(1.0 - r);
    }
  }
  return 1.0;
}

void PddController::compute(const ControlInputs& in, ControlOutputs& out) noexcept {
  const Vector& q = *in.q;
  const Vector& qd = *in.qd;
  const Vector& q_rx = *in.q_rx;
  const Vector& qd_rx = *in.qd_rx;
  const double e = eta(in);
  out.eta = e;
  out.kv = kd_ + p_.B;
  out.kp = p_.kb;
  out.tau_held = (kd_ * e) * qd_rx + p_.kb * q_rx;
  if (force_on_) out.tau_held += force_gain_ * *in.jt_measured_force;
  if (fls_) {
    fls_->adaptation_error(e, q, qd, q_rx, qd_rx, error_);
    fls_->step(qd_rx, q_rx, qd, q, error_, in.period, out.xi, in.fls_remote, in.fls_local_out);
    out.tau_held += out.xi;
  }
}

std::unique_ptr<PddController> make_controller(Role role, int dof, const ControllerParams& p) {
  return std::make_unique<PddController>(role, dof, p);
}

double DelayRateEstimator::update(double t, double measured_delay) noexcept {
  if (have_last_ && t > last_t_) {
    const double dt = t - last_t_;
    const double raw = (measured_delay - last_d_) / dt;
    // First-order low-pass, discretised exactly for a step of dt.
    if (dt != gain_dt_) {  // samples mostly arrive one period apart: one exp() per step size
      gain_dt_ = dt;
      gain_ = 1.0 - std::exp(-2.0 * M_PI * cutoff_hz_ * dt);
    }
    rate_ += gain_ * (raw - rate_);
  }
  have_last_ = true;
  last_t_ = t;
  last_d_ = measured_delay;
  return rate_;
}

}  // namespace teleop::control
