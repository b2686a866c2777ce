#pragma once

#include "teleop/control/controller.hpp"

namespace teleop::control {

/// The time-domain passivity approach over the delayed channel (Ryu, Artigas & Preusche,
/// Mechatronics 20(7) 2010; docs/control.md, "TDPA"), position-position architecture: the
/// coupling of pd_d (η = 1) on each side,
///   F = k_d (q̇_j^d − q̇) + k_b (q_j^d − q),   τ = F − α q̇ − B q̇ + G(q),
/// with a passivity observer and controller on each side's port. The port's power into the
/// robot is P = F·q̇ (all joints: one n-DOF port); per tick the port's input energy
/// E_in += h max(−P, 0) (the robot pushing into the channel) is sent to the other side,
/// the output energy E_out += h max(P, 0). The observer W = E_in^remote(as received) − E_out
/// must stay ≥ 0 (the channel cannot give more than the other port put in); when this
/// tick's P would make it negative the controller adds the damping α = −W/(h ‖q̇‖²) along
/// q̇, which brings W to 0 exactly.
class TdpaController final : public Controller {
 public:
  /// controlled: false runs the observers only (α = 0), for the tests that show the
  /// energy going negative without the controller.
  TdpaController(int dof, const ControllerParams& common, bool controlled);
  void compute(const ControlInputs& in, ControlOutputs& out) noexcept override;
  const ControllerParams& params() const noexcept override { return p_; }
  bool force_terms_on() const noexcept override { return false; }

  double energy_in() const noexcept { return e_in_; }    // J, sent to the other side
  double energy_out() const noexcept { return e_out_; }  // J
  /// The observer after this tick's controller: E_in^remote − E_out (J).
  double observed() const noexcept { return observed_; }
  double damping() const noexcept { return alpha_; }  // N·m·s/rad, this tick's α

 private:
  ControllerParams p_;
  bool controlled_;
  Vector force_;  // F, N·m
  double e_in_ = 0.0, e_out_ = 0.0, observed_ = 0.0, alpha_ = 0.0;
};

}  // namespace teleop::control
