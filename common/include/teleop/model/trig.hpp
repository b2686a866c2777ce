#pragma once

#include <cmath>

namespace teleop::model {

/// sin and cos of an angle that moves by small steps between calls (RK4 stages, ticks).
///
/// Keeps sin/cos of a base angle b computed by libm and evaluates a = b + δ with the
/// addition theorem, sin δ and cos δ from their Taylor series. For |δ| ≤ kMaxStep the
/// truncation error is below 1e-18, so the result equals libm's to a few ulp; a larger
/// step re-bases with libm. It removes almost all libm calls from the integrator, which
/// is where the batch simulator spent most of its time (docs/results.md).
class AngleTrig {
 public:
  static constexpr double kMaxStep = 0.1;  // rad; δ¹¹/11! < 3e-19

  void eval(double a, double& s, double& c) noexcept {
    const double d = a - base_;
    if (!(std::fabs(d) <= kMaxStep)) {  // also catches NaN: libm propagates it
      base_ = a;
      sb_ = std::sin(a);
      cb_ = std::cos(a);
      s = sb_;
      c = cb_;
      return;
    }
    const double d2 = d * d;
    const double sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0 * (1.0 - d2 / 72.0))));
    const double cd =
        1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0 * (1.0 - d2 / 90.0))));
    s = sb_ * cd + cb_ * sd;
    c = cb_ * cd - sb_ * sd;
  }

 private:
  double base_ = 0.0, sb_ = 0.0, cb_ = 1.0;
};

}  // namespace teleop::model
