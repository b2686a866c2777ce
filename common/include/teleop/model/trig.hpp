#pragma once

#include <cmath>

namespace teleop::model {

/// sin and cos of an angle that moves by small steps between calls (RK4 stages, ticks).
///
/// Keeps sin/cos of a base angle b computed by libm and evaluates a = b + δ with the
/// addition theorem, sin δ and cos δ from their Taylor series. For |δ| ≤ kMaxStep the
/// truncation error is below 3e-18 (δ⁷/7! and δ⁸/8!), so the result equals libm's to a
/// few ulp; a larger step re-bases with libm. An arm moving at 1 rad/s re-bases about
/// every 10 ms, so almost all libm calls leave the integrator, where they were most of
/// the batch simulator's time; the short polynomials keep the dependency chain of an
/// RK4 stage short (docs/results.md).
class AngleTrig {
 public:
  static constexpr double kMaxStep = 0.01;  // rad; δ⁷/7! < 2e-18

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
    // Horner form with constant coefficients: multiplications only (a division by 6.0
    // is not turned into a multiplication without -ffast-math).
    const double d2 = d * d;
    const double sd = d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120)));
    const double cd = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720)));
    s = sb_ * cd + cb_ * sd;
    c = cb_ * cd - sb_ * sd;
  }

 private:
  double base_ = 0.0, sb_ = 0.0, cb_ = 1.0;
};

}  // namespace teleop::model
