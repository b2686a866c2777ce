#include "teleop/control/wave_controller.hpp"

#include <cmath>

#include "teleop/util/error.hpp"

namespace teleop::control {

WaveController::WaveController(Role, int dof, const ControllerParams& common,
                               const WaveParams& wave)
    : p_(common), w_(wave) {
  if (dof < 1) throw InputError("wave controller: dof must be >= 1");
  if (wave.b.size() != 1 && wave.b.size() != dof)
    throw InputError("controller.wave.b: expected one entry or one per joint (" +
                     std::to_string(dof) + "), got " + std::to_string(wave.b.size()));
  b_ = wave.b.size() == 1 ? Vector::Constant(dof, wave.b[0]) : wave.b;
  if (!(b_.array() > 0.0).all() || !b_.allFinite())
    throw InputError("controller.wave.b: every entry must be > 0");
  if (!(wave.filter_hz >= 0.0) || !std::isfinite(wave.filter_hz))
    throw InputError("controller.wave.filter_hz: expected a number >= 0");
  sqrt2b_ = (2.0 * b_).cwiseSqrt();
  w_in_ = Vector::Zero(dof);
  w_out_ = Vector::Zero(dof);
  w_filtered_ = Vector::Zero(dof);
  q_last_ = Vector::Zero(dof);
}

double WaveController::gain_for_rate(double rate) noexcept {
  if (!std::isfinite(rate)) return 1.0;  // no estimate: the constant-delay channel
  if (rate <= 0.0) return 1.0;
  if (rate >= 1.0) return 0.0;
  return std::sqrt(1.0 - rate);
}

void WaveController::compute(const ControlInputs& in, ControlOutputs& out) noexcept {
  const Vector& q = *in.q;
  const Vector& qd = *in.qd;
  // The outgoing wave answers the last tick's incoming one with the mean velocity of the
  // tick over which its torque was held (docs/control.md, "Wave variables", the sampled
  // port): w_out = √(2b) (q_k − q_{k−1})/h − w_in,k−1. With it the port is passive in
  // discrete time; with q̇_k instead it reflects more than it receives near the Nyquist rate.
  if (!have_last_) {
    q_last_ = q;
    have_last_ = true;
  }
  w_out_ = sqrt2b_.cwiseProduct((q - q_last_) / in.period) - w_in_;
  q_last_ = q;
  // This tick's incoming wave: v at the leader, u at the follower (zero before the first
  // sample), times the variable-delay gain, then low-passed.
  f_ = w_.delay_gain ? gain_for_rate(in.delay_rate_estimated) : 1.0;
  if (in.wave_rx != nullptr && in.wave_rx->size() == w_in_.size())
    w_in_ = f_ * *in.wave_rx;
  else
    w_in_.setZero();
  if (w_.filter_hz > 0.0) {
    // Exact discretisation of ẇ = λ (w_in − w), λ = 2π f_c: gain ≤ 1 at every frequency.
    if (in.period != alpha_period_) {
      alpha_ = 1.0 - std::exp(-2.0 * M_PI * w_.filter_hz * in.period);
      alpha_period_ = in.period;
    }
    w_filtered_ += alpha_ * (w_in_ - w_filtered_);
    w_in_ = w_filtered_;
  }
  // τ = √(2b) w − (b + B) q̇ + G(q): the held part is √(2b) w, the local part −kv q̇; a
  // per-joint b above the smallest is held at the tick's q̇ (kv is one number for all joints).
  const double b_min = b_.minCoeff();
  out.tau_held = sqrt2b_.cwiseProduct(w_in_) - (b_.array() - b_min).matrix().cwiseProduct(qd);
  out.kv = b_min + p_.B;
  out.kp = 0.0;
  out.xi.setZero();
  out.eta = 1.0;
  if (out.wave_tx.size() == w_out_.size()) out.wave_tx = w_out_;
}

}  // namespace teleop::control
