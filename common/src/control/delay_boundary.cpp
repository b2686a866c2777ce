#include "teleop/control/delay_boundary.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace teleop::control {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// The smallest x ≥ 0 with x ≡ a (mod 2π).
double wrap_positive(double a) {
  double x = std::fmod(a, 2.0 * kPi);
  if (x < 0) x += 2.0 * kPi;
  return x;
}

std::string describe(const DelayBoundary& b) {
  char buf[256];
  if (!b.stable_without_delay)
    std::snprintf(buf, sizeof buf, "unstable even without delay (B + (1 - eta) kd <= 0)");
  else if (b.delay_independent)
    std::snprintf(buf, sizeof buf,
                  "stable for every constant delay (no crossing: B^2 + 2 kd B + (1 - eta^2) kd^2 "
                  ">= 2 J kb)");
  else
    std::snprintf(buf, sizeof buf,
                  "critical round trip %.6f s (one way %.6f s), omega_c %.6f rad/s, phi %.6f "
                  "rad, %s mode",
                  b.round_trip, 0.5 * b.round_trip, b.omega_c, b.phi,
                  b.branch < 0 ? "difference" : "sum");
  return buf;
}

}  // namespace

DelayBoundary linear_delay_boundary(const LinearLoop& l) {
  DelayBoundary b;
  b.round_trip = std::numeric_limits<double>::infinity();
  // τ = 0: P + N = J s² + ((1 + η) k_d + B) s + 2 k_b and P − N = s (J s + B + (1 − η) k_d).
  b.stable_without_delay =
      l.J > 0 && l.kb > 0 && (1 + l.eta) * l.kd + l.B > 0 && l.B + (1 - l.eta) * l.kd > 0;
  // |P(iω)|² − |N(iω)|² = ω² (J² ω² − c): one crossing frequency when c > 0.
  const double c = 2 * l.J * l.kb - l.B * l.B - 2 * l.kd * l.B - (1 - l.eta * l.eta) * l.kd * l.kd;
  b.delay_independent = b.stable_without_delay && c <= 0;
  if (b.stable_without_delay && !b.delay_independent) {
    const double w = std::sqrt(c) / l.J;
    b.omega_c = w;
    b.phi = std::atan2((l.kd + l.B) * w, l.kb - l.J * w * w) - std::atan2(l.eta * l.kd * w, l.kb);
    // P = −N e^{−iωτ/2}: ωτ/2 ≡ π − φ; P = +N e^{−iωτ/2}: ωτ/2 ≡ −φ (mod 2π).
    const double diff = wrap_positive(kPi - b.phi), sum = wrap_positive(-b.phi);
    b.branch = diff <= sum ? -1 : 1;
    b.round_trip = 2.0 * (diff <= sum ? diff : sum) / w;
  }
  b.text = describe(b);
  return b;
}

}  // namespace teleop::control
