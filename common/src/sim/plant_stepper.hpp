#pragma once
// Private: the RK4 integrator of an endpoint's plant, instantiated per robot model type
// so that a stage makes no virtual call into the model and loops over a compile-time
// number of joints where the model fixes it (planar2). docs/simulation.md §2 step 5.

#include <array>
#include <memory>
#include <vector>

#include "teleop/env/environment.hpp"
#include "teleop/env/operator_model.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/model/robot_model.hpp"

namespace teleop::sim::detail {

/// One plant's inputs over an integration and its state.
struct PlantStepperInputs {
  const double* held;
  double kv, kp;
  double* q;
  double* qd;
};

/// τ = clip(held − kv q̇ − kp q + G(q)) + τ_ext(t, q, q̇) with τ_ext the operator's torque
/// (leader) or −Jᵀ F_e (follower), integrated over [t, t + h] in `substeps` RK4 steps;
/// clip bounds each joint's motor torque to ±limit_i (docs/models.md §7).
/// A device's stepper (make_plant_stepper's effort_input) takes `held` as the motors'
/// whole torque instead, constant over the period and clipped by the caller:
/// τ = held + τ_ext (kv and kp unused), no gravity compensation added.
class PlantStepper {
 public:
  virtual ~PlantStepper() = default;
  virtual void integrate(double t, const double* held, double kv, double kp, double* q,
                         double* qd) noexcept = 0;

  using Inputs = PlantStepperInputs;
  /// Integrates this plant (a) and `other` (b) together, interleaved stage by stage, when
  /// both are of the same kind; returns false (and does nothing) otherwise. Same numbers
  /// as two integrate() calls.
  virtual bool integrate_pair(PlantStepper& other, double t, const Inputs& a,
                              const Inputs& b) noexcept = 0;

  /// Whether a stage clipped a joint torque since the last call.
  bool take_saturated() noexcept {
    const bool s = saturated_;
    saturated_ = false;
    return s;
  }

 protected:
  bool saturated_ = false;
};

/// τ_i clipped to ±limit_i, i < n; true if one was clipped (a NaN passes unchanged).
inline bool clip_torque(double* tau, const double* limit, int n) noexcept {
  bool clipped = false;
  for (int i = 0; i < n; ++i) {
    if (tau[i] > limit[i]) {
      tau[i] = limit[i];
      clipped = true;
    } else if (tau[i] < -limit[i]) {
      tau[i] = -limit[i];
      clipped = true;
    }
  }
  return clipped;
}

/// Exactly one of op / environment is set. torque_limit: N·m per joint (+inf: none).
/// effort_input: a device's plant (the class comment), the generic RK4 for every model.
std::unique_ptr<PlantStepper> make_plant_stepper(model::RobotModel& robot,
                                                 env::ImpedanceOperator* op,
                                                 const env::Environment* environment, double period,
                                                 int substeps, const model::Vector& torque_limit,
                                                 bool effort_input = false);

/// planar2 driven by an operator, or touching a Wall or FreeSpace: the two-lane RK4 of
/// planar2_rk4.cpp (the same numbers as the generic stepper). Null for other parts.
std::unique_ptr<PlantStepper> make_planar2_stepper(model::Planar2& robot,
                                                   env::ImpedanceOperator* op,
                                                   const env::Environment* environment,
                                                   double period, int substeps,
                                                   const model::Vector& torque_limit);

}  // namespace teleop::sim::detail
