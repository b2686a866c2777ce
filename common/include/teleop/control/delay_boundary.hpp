#pragma once

// The exact delay boundary of the linear one-joint loop (docs/sweep.md, "The exact
// boundary"): one link, no gravity, no environment, no operator force, constant delays.
// There the law of docs/controllers.md §1 gives the characteristic equation
//   P(s)² − N(s)² e^{−sτ} = 0,  P(s) = J s² + (k_d + B) s + k_b,  N(s) = η k_d s + k_b,
// τ = d_fwd + d_bwd the round trip. It factors into P = +N e^{−sτ/2} (the sum mode, the
// two sides moving together) and P = −N e^{−sτ/2} (the difference mode, q_l − q_f).

#include <string>

namespace teleop::control {

/// The loop's constants: J the link's inertia about its joint (kg·m²), the gains of
/// docs/controllers.md §1, η the velocity factor (1 for p_d, pd_d, and pd_d_gamma under a
/// constant delay).
struct LinearLoop {
  double J = 1.0, kd = 0.0, kb = 1.0, B = 0.0, eta = 1.0;
};

struct DelayBoundary {
  /// Stable without delay (τ = 0), apart from the sum mode's root at s = 0 (the common
  /// position is free). When false nothing below applies: unstable for every τ.
  bool stable_without_delay = false;
  /// No root reaches the imaginary axis for any τ: stable for every round trip.
  bool delay_independent = false;
  double omega_c = 0.0;     // rad/s, the crossing frequency: |P(iω)| = |N(iω)|, ω > 0
  double phi = 0.0;         // rad, arg P(iω_c) − arg N(iω_c), in (−π, π]
  double round_trip = 0.0;  // s, critical τ_c: stable for τ < τ_c, unstable for τ > τ_c
  int branch = 0;           // the mode that crosses first: −1 difference, +1 sum
  std::string text;         // one line: the numbers above, or why there is no crossing
};

/// The closed form of docs/sweep.md. Every crossing at ω_c moves a pair of roots into the
/// right half plane, so the first crossing is the boundary. Needs J > 0, k_b > 0.
DelayBoundary linear_delay_boundary(const LinearLoop& loop);

}  // namespace teleop::control
