// The fuzzy logic system of docs/controllers.md §4–5 (paper eqs. 8–10, 15–17): FuzzyInput's
// recursive memberships against the direct formula, the rule basis (sum 1, non-negative,
// clamping, rule index r = i_velocity·N + i_position), and FuzzyCompensator::step()
// (output from Θ before the update, forward-Euler update, leakage) against hand
// computations that use only the formulas of docs/controllers.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "teleop/control/fuzzy_system.hpp"
#include "teleop/util/error.hpp"

namespace {

using teleop::control::FlsMemberships;
using teleop::control::FlsParams;
using teleop::control::FuzzyCompensator;
using teleop::control::FuzzyInput;
using teleop::control::Vector;

constexpr double kPi = 3.141592653589793;

/// docs/controllers.md §4 written out: N Gaussian sets over [lo, hi], σ = (hi − lo)/(N − 1),
/// centres lo + i σ, membership exp(−((x − c)/σ)²) after clamping, normalised to sum 1.
std::vector<double> hand_memberships(int n, double lo, double hi, double x) {
  const double sigma = (hi - lo) / (n - 1);
  const double xc = std::min(std::max(x, lo), hi);
  std::vector<double> mu(static_cast<size_t>(n));
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double z = (xc - (lo + i * sigma)) / sigma;
    mu[static_cast<size_t>(i)] = std::exp(-z * z);
    sum += mu[static_cast<size_t>(i)];
  }
  for (double& m : mu) m /= sum;
  return mu;
}

/// The N² basis values ξ_r = μ_v,i μ_q,j / Σw with r = i·N + j.
std::vector<double> hand_basis(const FlsParams& p, double v, double q) {
  const int n = p.sets_per_input;
  const auto mv = hand_memberships(n, p.velocity_lo, p.velocity_hi, v);
  const auto mq = hand_memberships(n, p.position_lo, p.position_hi, q);
  std::vector<double> xi(static_cast<size_t>(n * n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      xi[static_cast<size_t>(i * n + j)] = mv[static_cast<size_t>(i)] * mq[static_cast<size_t>(j)];
  return xi;
}

FlsParams params_with_sets(int n) {
  FlsParams p;
  p.sets_per_input = n;
  // Deliberately different ranges so that swapping the inputs changes the numbers.
  p.velocity_lo = -2.0;
  p.velocity_hi = 2.0;
  p.position_lo = -kPi;
  p.position_hi = kPi;
  return p;
}

class FuzzySets : public ::testing::TestWithParam<int> {};

// The recursion (two exp() and N products) against the direct formula normalised:
// 1e-14 absolute (measured ≤ 1.3e-15 up to N = 15; values are ≤ 1). The recursion's
// error grows with the distance from the nearest centre, so also a relative bound on
// each value: 1e-12 (measured ≤ 1.1e-13 at N = 15, where the tails are ~1e-85).
TEST_P(FuzzySets, NormalizedEqualsDirectFormula) {
  const int n = GetParam();
  std::mt19937 rng(static_cast<unsigned>(n));
  for (const auto& range : {std::pair<double, double>{-2.0, 2.0}, {-kPi, kPi}, {0.5, 7.0}}) {
    const double lo = range.first, hi = range.second;
    FuzzyInput in(n, lo, hi);
    ASSERT_EQ(in.sets(), n);
    std::uniform_real_distribution<double> u(lo - 1.0, hi + 1.0);  // includes clamping
    std::vector<double> fast(static_cast<size_t>(n)), direct(static_cast<size_t>(n));
    for (int k = 0; k < 20000; ++k) {
      const double x = u(rng);
      in.normalized(x, fast.data());
      in.memberships_direct(x, direct.data());
      double sum = 0.0, fast_sum = 0.0;
      for (double d : direct) sum += d;
      for (int i = 0; i < n; ++i) {
        const double ref = direct[static_cast<size_t>(i)] / sum;
        const double got = fast[static_cast<size_t>(i)];
        ASSERT_NEAR(got, ref, 1e-14) << "x = " << x << ", set " << i;
        ASSERT_LE(std::fabs(got - ref), 1e-12 * ref) << "x = " << x << ", set " << i;
        fast_sum += got;
      }
      ASSERT_NEAR(fast_sum, 1.0, 1e-14) << "x = " << x;
    }
  }
}

// The reference itself against the formula of docs/controllers.md §4 (it is what the previous
// test trusts): 4 ulp relative, the same exp() of the same argument up to rounding.
TEST_P(FuzzySets, DirectFormulaIsTheSpecFormula) {
  const int n = GetParam();
  const double lo = -1.5, hi = 2.5;
  FuzzyInput in(n, lo, hi);
  const double sigma = (hi - lo) / (n - 1);
  std::mt19937 rng(100u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> u(lo - 2.0, hi + 2.0);
  std::vector<double> direct(static_cast<size_t>(n));
  for (int k = 0; k < 5000; ++k) {
    const double x = u(rng);
    in.memberships_direct(x, direct.data());
    const double xc = std::min(std::max(x, lo), hi);
    for (int i = 0; i < n; ++i) {
      const double z = (xc - (lo + i * sigma)) / sigma;
      const double ref = std::exp(-z * z);
      ASSERT_LE(std::fabs(direct[static_cast<size_t>(i)] - ref), 1e-15 * ref + 1e-300)
          << "x = " << x << ", set " << i;
    }
  }
}

// The basis: N² values, non-negative, summing to 1 (1e-14: N² ≤ 225 products of values
// each within 1e-15), equal to the outer product of the hand-computed memberships (1e-14).
TEST_P(FuzzySets, BasisIsNormalisedOuterProduct) {
  const int n = GetParam();
  const FlsParams p = params_with_sets(n);
  FuzzyCompensator fls(2, p);
  ASSERT_EQ(fls.rules(), n * n);
  std::mt19937 rng(200u + static_cast<unsigned>(n));
  std::uniform_real_distribution<double> v(-3.0, 3.0), q(-4.0, 4.0);
  std::vector<double> xi(static_cast<size_t>(n * n));
  for (int k = 0; k < 3000; ++k) {
    const double vel = v(rng), pos = q(rng);
    fls.basis(vel, pos, xi.data());
    const auto ref = hand_basis(p, vel, pos);
    double sum = 0.0;
    for (size_t r = 0; r < xi.size(); ++r) {
      ASSERT_GE(xi[r], 0.0);
      ASSERT_NEAR(xi[r], ref[r], 1e-14) << "rule " << r << " at (" << vel << ", " << pos << ")";
      sum += xi[r];
    }
    ASSERT_NEAR(sum, 1.0, 1e-14);
  }
}

// Inputs are clamped to [lo, hi] before the memberships: the basis beyond a bound is
// bitwise the basis at the bound.
TEST_P(FuzzySets, InputsOutsideTheRangeAreClamped) {
  const int n = GetParam();
  const FlsParams p = params_with_sets(n);
  FuzzyCompensator fls(1, p);
  const size_t r = static_cast<size_t>(n * n);
  std::vector<double> at(r), beyond(r);
  const double pos = 0.4, vel = -0.7;
  for (double over : {1e-9, 0.3, 5.0, 1e6}) {
    fls.basis(p.velocity_hi, pos, at.data());
    fls.basis(p.velocity_hi + over, pos, beyond.data());
    EXPECT_EQ(at, beyond) << "velocity above hi by " << over;
    fls.basis(p.velocity_lo, pos, at.data());
    fls.basis(p.velocity_lo - over, pos, beyond.data());
    EXPECT_EQ(at, beyond) << "velocity below lo by " << over;
    fls.basis(vel, p.position_hi, at.data());
    fls.basis(vel, p.position_hi + over, beyond.data());
    EXPECT_EQ(at, beyond) << "position above hi by " << over;
    fls.basis(vel, p.position_lo, at.data());
    fls.basis(vel, p.position_lo - over, beyond.data());
    EXPECT_EQ(at, beyond) << "position below lo by " << over;
  }
  // And FuzzyInput on its own.
  FuzzyInput in(n, -1.0, 3.0);
  std::vector<double> a(static_cast<size_t>(n)), b(static_cast<size_t>(n));
  in.normalized(3.0, a.data());
  in.normalized(42.0, b.data());
  EXPECT_EQ(a, b);
  in.normalized(-1.0, a.data());
  in.normalized(-42.0, b.data());
  EXPECT_EQ(a, b);
  // Not vacuous: inside the range the basis does change.
  in.normalized(2.0, b.data());
  EXPECT_NE(a, b);
}

// Rule index r = i_velocity·N + i_position: at the centre pair (c_vel_i, c_pos_j) the
// largest basis value is rule i·N + j (strictly: the neighbours are e^{-1} smaller).
TEST_P(FuzzySets, RuleIndexIsVelocityMajor) {
  const int n = GetParam();
  const FlsParams p = params_with_sets(n);
  FuzzyCompensator fls(1, p);
  const double sv = (p.velocity_hi - p.velocity_lo) / (n - 1);
  const double sq = (p.position_hi - p.position_lo) / (n - 1);
  std::vector<double> xi(static_cast<size_t>(n * n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      fls.basis(p.velocity_lo + i * sv, p.position_lo + j * sq, xi.data());
      const auto top = std::max_element(xi.begin(), xi.end()) - xi.begin();
      EXPECT_EQ(top, i * n + j) << "velocity set " << i << ", position set " << j;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sets2To15, FuzzySets, ::testing::Range(2, 16),
                         [](const ::testing::TestParamInfo<int>& i) {
                           return "N" + std::to_string(i.param);
                         });

TEST(FuzzyInput, RejectsInvalidConfiguration) {
  EXPECT_THROW(FuzzyInput(1, -1.0, 1.0), teleop::InputError);
  EXPECT_THROW(FuzzyInput(0, -1.0, 1.0), teleop::InputError);
  EXPECT_THROW(FuzzyInput(5, 1.0, 1.0), teleop::InputError);
  EXPECT_THROW(FuzzyInput(5, 2.0, -2.0), teleop::InputError);
  FlsParams p;
  p.sets_per_input = 1;
  EXPECT_THROW(FuzzyCompensator(2, p), teleop::InputError);
  EXPECT_NO_THROW(FuzzyInput(2, -1.0, 1.0));
}

// ---------------------------------------------------------------------------------------
// FuzzyCompensator::step(). Hand computation with docs/controllers.md §4–5:
//   Ξ̂_k = Σ_r ¹Θ_{k,r} ξ¹_r(q̇_rx,k, q_rx,k) + Σ_r ²Θ_{k,r} ξ²_r(q̇_k, q_k)   (Θ before update)
//   Θ^p ← Θ^p + h (Γ_p ξ^p e_k − σ_leak Θ^p)
// Tolerance 1e-14 relative: a few roundings per product and a sum of N² terms.

struct StepInputs {
  Vector qd_rx, q_rx, qd, q, e;
};

StepInputs inputs_a() {
  StepInputs s{Vector(2), Vector(2), Vector(2), Vector(2), Vector(2)};
  s.qd_rx << 0.6, -1.1;
  s.q_rx << 0.3, 1.4;
  s.qd << -0.4, 0.9;
  s.q << 0.5, 1.0;
  s.e << 0.8, -1.3;
  return s;
}

StepInputs inputs_b() {
  StepInputs s{Vector(2), Vector(2), Vector(2), Vector(2), Vector(2)};
  s.qd_rx << -0.2, 1.5;
  s.q_rx << -0.9, 2.2;
  s.qd << 1.1, -0.3;
  s.q << -1.2, 0.1;
  s.e << -0.5, 0.7;
  return s;
}

FlsParams step_params() {
  FlsParams p = params_with_sets(5);
  p.gamma1 = 20.0;
  p.gamma2 = 7.0;   // different from Γ_1 so that swapping the two systems shows
  p.leakage = 0.5;  // large enough for its effect to be far above round-off
  return p;
}

double rel_tol(double ref) { return 1e-14 * std::max(1e-3, std::fabs(ref)); }

TEST(FuzzyCompensator, FirstStepOutputsZeroThenThetaIsOneEulerStep) {
  const FlsParams p = step_params();
  FuzzyCompensator fls(2, p);
  const StepInputs a = inputs_a();
  const double h = 1e-3;
  Vector xi = Vector::Constant(2, 99.0);
  fls.step(a.qd_rx, a.q_rx, a.qd, a.q, a.e, h, xi);
  EXPECT_EQ(xi[0], 0.0) << "Θ starts at 0 and the output uses Θ before the update";
  EXPECT_EQ(xi[1], 0.0);
  for (int k = 0; k < 2; ++k) {
    const auto b1 = hand_basis(p, a.qd_rx[k], a.q_rx[k]);  // remote state, system 1
    const auto b2 = hand_basis(p, a.qd[k], a.q[k]);        // local state, system 2
    const double* t1 = fls.theta(k, 0);
    const double* t2 = fls.theta(k, 1);
    for (size_t r = 0; r < b1.size(); ++r) {
      const double e1 = h * p.gamma1 * b1[r] * a.e[k];
      const double e2 = h * p.gamma2 * b2[r] * a.e[k];
      ASSERT_NEAR(t1[r], e1, rel_tol(e1)) << "joint " << k << ", rule " << r;
      ASSERT_NEAR(t2[r], e2, rel_tol(e2)) << "joint " << k << ", rule " << r;
    }
  }
}

TEST(FuzzyCompensator, SecondStepUsesThetaBeforeItsUpdate) {
  const FlsParams p = step_params();
  FuzzyCompensator fls(2, p);
  const StepInputs a = inputs_a(), b = inputs_b();
  const double h = 1e-3, h2 = 2.5e-3;  // a different period on the second step
  Vector xi(2);
  fls.step(a.qd_rx, a.q_rx, a.qd, a.q, a.e, h, xi);
  // Θ after step 1, by hand.
  std::vector<std::vector<double>> th1(2), th2(2);
  for (int k = 0; k < 2; ++k) {
    th1[k] = hand_basis(p, a.qd_rx[k], a.q_rx[k]);
    th2[k] = hand_basis(p, a.qd[k], a.q[k]);
    for (double& t : th1[k]) t *= h * p.gamma1 * a.e[k];
    for (double& t : th2[k]) t *= h * p.gamma2 * a.e[k];
  }
  fls.step(b.qd_rx, b.q_rx, b.qd, b.q, b.e, h2, xi);
  for (int k = 0; k < 2; ++k) {
    const auto b1 = hand_basis(p, b.qd_rx[k], b.q_rx[k]);
    const auto b2 = hand_basis(p, b.qd[k], b.q[k]);
    double expected = 0.0, size = 0.0;
    for (size_t r = 0; r < b1.size(); ++r) {
      expected += th1[k][r] * b1[r] + th2[k][r] * b2[r];
      size += std::fabs(th1[k][r] * b1[r]) + std::fabs(th2[k][r] * b2[r]);
    }
    ASSERT_GT(size, 1e-6);
    EXPECT_NEAR(xi[k], expected, 1e-14 * size) << "joint " << k;
    // Θ after step 2: (1 − h2 σ) Θ + h2 Γ ξ(x_b) e_b.
    const double* t1 = fls.theta(k, 0);
    const double* t2 = fls.theta(k, 1);
    for (size_t r = 0; r < b1.size(); ++r) {
      const double e1 = th1[k][r] + h2 * (p.gamma1 * b1[r] * b.e[k] - p.leakage * th1[k][r]);
      const double e2 = th2[k][r] + h2 * (p.gamma2 * b2[r] * b.e[k] - p.leakage * th2[k][r]);
      ASSERT_NEAR(t1[r], e1, 1e-14 * (std::fabs(th1[k][r]) + std::fabs(e1)) + 1e-300)
          << "joint " << k << ", rule " << r;
      ASSERT_NEAR(t2[r], e2, 1e-14 * (std::fabs(th2[k][r]) + std::fabs(e2)) + 1e-300)
          << "joint " << k << ", rule " << r;
    }
  }
}

// With e = 0 only the leakage acts: Θ_n = (1 − h σ)^n Θ_0, and the output with fixed
// inputs decays by the same factor. 1000 steps: 1e-12 relative (1000 roundings).
TEST(FuzzyCompensator, LeakageDecaysThetaWhenErrorIsZero) {
  const FlsParams p = step_params();
  FuzzyCompensator fls(2, p);
  const StepInputs a = inputs_a();
  const double h = 1e-3;
  Vector xi(2);
  fls.step(a.qd_rx, a.q_rx, a.qd, a.q, a.e, h, xi);
  const std::vector<double> t0(fls.theta(1, 0), fls.theta(1, 0) + fls.rules());
  const Vector zero = Vector::Zero(2);
  fls.step(a.qd_rx, a.q_rx, a.qd, a.q, zero, h, xi);
  const Vector xi_first = xi;
  ASSERT_GT(xi_first.cwiseAbs().minCoeff(), 1e-6);
  const int steps = 1000;
  for (int s = 1; s < steps; ++s) fls.step(a.qd_rx, a.q_rx, a.qd, a.q, zero, h, xi);
  const double factor = std::pow(1.0 - h * p.leakage, steps);
  ASSERT_LT(factor, 0.7);  // a visible decay (σ h n = 0.5)
  const double* t = fls.theta(1, 0);
  for (int r = 0; r < fls.rules(); ++r)
    EXPECT_NEAR(t[r], factor * t0[static_cast<size_t>(r)],
                1e-12 * std::fabs(t0[static_cast<size_t>(r)]) + 1e-300)
        << "rule " << r;
  // Output at step n uses Θ_{n−1}: xi_n = (1 − hσ)^{n−1} xi_1.
  const double out_factor = std::pow(1.0 - h * p.leakage, steps - 1);
  for (int k = 0; k < 2; ++k)
    EXPECT_NEAR(xi[k], out_factor * xi_first[k], 1e-12 * std::fabs(xi_first[k]));
}

TEST(FuzzyCompensator, NoLeakageAndZeroErrorKeepsTheta) {
  FlsParams p = step_params();
  p.leakage = 0.0;
  FuzzyCompensator fls(2, p);
  const StepInputs a = inputs_a(), b = inputs_b();
  Vector xi(2);
  fls.step(a.qd_rx, a.q_rx, a.qd, a.q, a.e, 1e-3, xi);
  const std::vector<double> before(fls.theta(0, 1), fls.theta(0, 1) + fls.rules());
  const Vector zero = Vector::Zero(2);
  for (int s = 0; s < 10; ++s) fls.step(b.qd_rx, b.q_rx, b.qd, b.q, zero, 1e-3, xi);
  const std::vector<double> after(fls.theta(0, 1), fls.theta(0, 1) + fls.rules());
  EXPECT_EQ(before, after);
}

// The joints are independent systems: joint 1's error does not touch joint 0's Θ.
TEST(FuzzyCompensator, JointsAreIndependent) {
  const FlsParams p = step_params();
  FuzzyCompensator fls(2, p);
  StepInputs a = inputs_a();
  a.e[0] = 0.0;
  Vector xi(2);
  fls.step(a.qd_rx, a.q_rx, a.qd, a.q, a.e, 1e-3, xi);
  for (int r = 0; r < fls.rules(); ++r) {
    EXPECT_EQ(fls.theta(0, 0)[r], 0.0);
    EXPECT_EQ(fls.theta(0, 1)[r], 0.0);
  }
  double sum = 0.0;
  for (int r = 0; r < fls.rules(); ++r) sum += std::fabs(fls.theta(1, 0)[r]);
  EXPECT_GT(sum, 0.0);
}

// The batch simulator hands a side's local memberships over with its sample
// (FlsMemberships): the receiver's FLS must give bitwise what it computes itself, and must
// ignore memberships of another FLS configuration.
TEST(FuzzyCompensator, HandedOverMembershipsGiveTheSameNumbers) {
  const FlsParams p = step_params();
  const StepInputs a = inputs_a(), b = inputs_b();
  const double h = 1e-3;
  // The sender's local inputs (qd, q) are the receiver's remote inputs.
  FuzzyCompensator sender(2, p), own(2, p), handed(2, p);
  FlsMemberships m;
  m.resize(2, p.sets_per_input);
  Vector xs(2), x_own(2), x_handed(2);
  for (int step = 0; step < 3; ++step) {
    const StepInputs& in = step % 2 ? b : a;
    sender.step(in.qd_rx, in.q_rx, in.qd, in.q, in.e, h, xs, nullptr, &m);
    ASSERT_TRUE(m.valid);
    own.step(in.qd, in.q, in.qd_rx, in.q_rx, in.e, h, x_own);
    handed.step(in.qd, in.q, in.qd_rx, in.q_rx, in.e, h, x_handed, &m);
    for (int k = 0; k < 2; ++k) {
      ASSERT_EQ(x_own[k], x_handed[k]) << "step " << step << ", joint " << k;
      for (int r = 0; r < own.rules(); ++r)
        ASSERT_EQ(own.theta(k, 0)[r], handed.theta(k, 0)[r]) << "rule " << r;
    }
  }
  // Poisoned values are used when the key matches (so the hand-over really happens) …
  FuzzyCompensator used(2, p), plain(2, p);
  for (double& v : m.values) v = 0.5;
  Vector xu(2), xp(2);
  used.step(a.qd, a.q, a.qd_rx, a.q_rx, a.e, h, xu, &m);
  plain.step(a.qd, a.q, a.qd_rx, a.q_rx, a.e, h, xp);
  EXPECT_NE(used.theta(0, 0)[0], plain.theta(0, 0)[0]);
  // … and ignored when the sender's position range differs.
  FlsParams other = p;
  other.position_hi = 3.0;
  FuzzyCompensator foreign(2, other), foreign_plain(2, other);
  foreign.step(a.qd, a.q, a.qd_rx, a.q_rx, a.e, h, xu, &m);
  foreign_plain.step(a.qd, a.q, a.qd_rx, a.q_rx, a.e, h, xp);
  for (int r = 0; r < foreign.rules(); ++r)
    ASSERT_EQ(foreign.theta(0, 0)[r], foreign_plain.theta(0, 0)[r]) << "rule " << r;
  m.valid = false;
  FuzzyCompensator invalid(2, p);
  invalid.step(a.qd, a.q, a.qd_rx, a.q_rx, a.e, h, xu, &m);
  EXPECT_EQ(invalid.theta(0, 0)[0], plain.theta(0, 0)[0]);
}

}  // namespace
