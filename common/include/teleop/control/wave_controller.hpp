#pragma once

#include <Eigen/Core>

#include "teleop/control/controller.hpp"

namespace teleop::control {

/// The wave-variable parameters (controller.wave, docs/control.md, "Wave variables").
struct WaveParams {
  /// Characteristic impedance b_i per joint (N·m·s/rad), each > 0; one entry: every joint.
  Vector b = Vector::Constant(1, 1.0);
  /// First-order low-pass of the received wave (Hz); 0: no filter.
  double filter_hz = 0.0;
  /// The variable-delay gain f = min(1, √(1 − ḋ̂)) on the received wave (Lozano, Chopra &
  /// Spong 2002: f² ≤ 1 − Ṫ keeps the channel passive), with ḋ̂ the estimated delay rate.
  bool delay_gain = true;
};

/// Joint-space wave variables (Niemeyer & Slotine 1991, 2004), both sides impedance ports:
/// with the power variables (q̇_i, F_i), F the effort a side puts into the channel,
///   u = (b q̇ + F)/√(2b) (leader → follower),  v = (b q̇ − F)/√(2b) (follower → leader).
/// Each side knows q̇ and the incoming wave w (v at the leader, u at the follower) and solves
/// the transform for the effort; the torque on its own robot is the channel's reaction:
///   leader:   F_l = b q̇_l − √(2b) v,  τ_l = −F_l;  sends u_l = √(2b) q̇_l − v
///   follower: F_f = √(2b) u − b q̇_f,  τ_f = F_f;   sends v_f = √(2b) q̇_f − u
/// i.e. on both sides τ = √(2b) w − b q̇ − B q̇ + G(q) and w_out = √(2b) q̇ − w, with the
/// common local damping B. Sampled (the port of docs/control.md, "Wave variables"): w_out
/// at tick k answers w_in of tick k−1 with the mean velocity (q_k − q_{k−1})/h of that tick. The
/// incoming w is first scaled by the variable-delay gain, then low-passed (both have gain ≤ 1:
/// passive). The force terms are off: force travels in w.
class WaveController final : public Controller {
 public:
  /// The law is the same on both sides (role unused). Throws InputError: b not
  /// of size 1 or dof, an entry not > 0, a negative cut-off.
  WaveController(Role role, int dof, const ControllerParams& common, const WaveParams& wave);
  void compute(const ControlInputs& in, ControlOutputs& out) noexcept override;
  const ControllerParams& params() const noexcept override { return p_; }
  bool force_terms_on() const noexcept override { return false; }

  /// The last tick's waves (for the energy of the channel, tests and logs): what came in
  /// after the gain and the filter, and what was sent.
  const Vector& wave_in() const noexcept { return w_in_; }
  const Vector& wave_out() const noexcept { return w_out_; }
  double delay_gain() const noexcept { return f_; }
  const Vector& impedance() const noexcept { return b_; }

  /// f = min(1, √(1 − ḋ)) (0 for ḋ ≥ 1), the largest gain ≤ 1 with f² ≤ 1 − ḋ.
  static double gain_for_rate(double rate) noexcept;

 private:
  ControllerParams p_;
  WaveParams w_;
  Vector b_, sqrt2b_;  // per joint
  Vector w_in_, w_out_, w_filtered_;
  Vector q_last_;  // q at the last tick (rad)
  bool have_last_ = false;
  double alpha_ = 1.0;          // low-pass step gain for the period it was computed for
  double alpha_period_ = -1.0;  // s
  double f_ = 1.0;
};

}  // namespace teleop::control
