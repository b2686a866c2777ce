// The exact delay boundary of the linear one-joint loop (docs/sweep.md, "The exact boundary")
// against a numerical count of the characteristic equation's right-half-plane roots.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "teleop/control/delay_boundary.hpp"

namespace {

using teleop::control::linear_delay_boundary;
using teleop::control::LinearLoop;
using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;

cd characteristic(const LinearLoop& l, cd s, double round_trip) {
  const cd p = l.J * s * s + (l.kd + l.B) * s + l.kb;
  const cd n = l.eta * l.kd * s + l.kb;
  return p * p - n * n * std::exp(-s * round_trip);
}

/// Roots of P² − N² e^{−sτ} with Re s > eps, by the argument principle on the half disc
/// Re s > eps, |s − eps| < R. Roots there satisfy |P| ≤ |N|, which bounds |s| by R/2.
int right_half_plane_roots(const LinearLoop& l, double round_trip, double eps = 1e-4) {
  const double a = (1 + l.eta) * l.kd + l.B;
  const double R = 2.0 * (a + std::sqrt(a * a + 8 * l.J * l.kb)) / (2 * l.J) + 1.0;
  double turn = 0.0;
  cd prev = characteristic(l, cd(eps, -R), round_trip);
  auto step = [&](cd s) {
    const cd g = characteristic(l, s, round_trip);
    turn += std::arg(g / prev);
    prev = g;
  };
  const int n_arc = 20000;
  for (int i = 1; i <= n_arc; ++i)  // −π/2 → π/2, counter-clockwise
    step(cd(eps, 0) + R * std::exp(cd(0, -kPi / 2 + kPi * i / n_arc)));
  const int n_line = 400000;
  for (int i = 1; i <= n_line; ++i)  // down the line Re s = eps
    step(cd(eps, R - 2.0 * R * i / n_line));
  return static_cast<int>(std::lround(turn / (2 * kPi)));
}

struct Case {
  const char* name;
  LinearLoop loop;
};

const Case kCases[] = {
    {"p_d J=1 kb=4 B=1", {1.0, 0.0, 4.0, 1.0, 1.0}},
    {"p_d J=0.2 kb=30 B=0.3", {0.2, 0.0, 30.0, 0.3, 1.0}},
    {"pd_d J=0.5 kd=2 kb=10 B=0.5", {0.5, 2.0, 10.0, 0.5, 1.0}},
    {"pd_d J=2 kd=0.5 kb=3 B=0.05", {2.0, 0.5, 3.0, 0.05, 1.0}},
    {"pd_d_e eta=0.7 J=1 kd=3 kb=20 B=0.2", {1.0, 3.0, 20.0, 0.2, 0.7}},
};

TEST(ExactBoundary, IssueClosedFormForPd) {
  // The issue's P+d formulas: ω_c = √(2 J k_b − B²)/J, φ = atan2(B ω_c, k_b − J ω_c²),
  // 2 T_c = 2 (π − φ)/ω_c.
  const LinearLoop l{1.5, 0.0, 6.0, 0.8, 1.0};
  const auto b = linear_delay_boundary(l);
  const double w = std::sqrt(2 * l.J * l.kb - l.B * l.B) / l.J;
  const double phi = std::atan2(l.B * w, l.kb - l.J * w * w);
  EXPECT_NEAR(b.omega_c, w, 1e-12);
  EXPECT_NEAR(b.phi, phi, 1e-12);
  EXPECT_NEAR(b.round_trip, 2 * (kPi - phi) / w, 1e-12);
  EXPECT_EQ(b.branch, -1);
}

TEST(ExactBoundary, RootOnTheImaginaryAxisAtTheBoundary) {
  for (const Case& c : kCases) {
    const auto b = linear_delay_boundary(c.loop);
    ASSERT_TRUE(b.stable_without_delay && !b.delay_independent) << c.name;
    const cd s(0, b.omega_c);
    const cd p = c.loop.J * s * s + (c.loop.kd + c.loop.B) * s + c.loop.kb;
    EXPECT_LT(std::abs(characteristic(c.loop, s, b.round_trip)), 1e-9 * std::norm(p)) << c.name;
  }
}

TEST(ExactBoundary, ArgumentPrincipleCountsRootsEachSideOfTheBoundary) {
  for (const Case& c : kCases) {
    const auto b = linear_delay_boundary(c.loop);
    const double tau = b.round_trip;
    // The difference mode crosses at τ_c, the sum mode at 2 (2π − φ)/ω_c, each a pair.
    const double tau_sum = 2 * (2 * kPi - b.phi) / b.omega_c;
    EXPECT_EQ(right_half_plane_roots(c.loop, 0.0), 0) << c.name;
    EXPECT_EQ(right_half_plane_roots(c.loop, 0.97 * tau), 0) << c.name;
    EXPECT_EQ(right_half_plane_roots(c.loop, 1.03 * tau), 2) << c.name;
    EXPECT_EQ(right_half_plane_roots(c.loop, 1.03 * tau_sum), 4) << c.name;
  }
}

TEST(ExactBoundary, DelayIndependentWhenDampingDominates) {
  // B² ≥ 2 J k_b for P+d; the paper's gains (k_d 5, k_b 10, B 25) on one follower link.
  const LinearLoop pd{1.0, 0.0, 2.0, 2.0, 1.0};
  const LinearLoop paper{0.03 + 0.23 * 0.3 * 0.3, 5.0, 10.0, 25.0, 1.0};
  for (const LinearLoop& l : {pd, paper}) {
    const auto b = linear_delay_boundary(l);
    EXPECT_TRUE(b.delay_independent);
    EXPECT_TRUE(std::isinf(b.round_trip));
    for (double tau : {0.5, 3.0, 10.0}) EXPECT_EQ(right_half_plane_roots(l, tau), 0) << tau;
  }
}

TEST(ExactBoundary, UnstableWithoutDelayIsReported) {
  const auto b = linear_delay_boundary({1.0, 2.0, 3.0, 0.0, 1.5});  // B + (1 − η) k_d < 0
  EXPECT_FALSE(b.stable_without_delay);
  EXPECT_NE(b.text.find("unstable even without delay"), std::string::npos);
}

}  // namespace
