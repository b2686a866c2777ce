// The controller family of docs/controllers.md §2 through control::make_controller, parameterized
// over the five types and both roles: the table (effective k_d, η, force terms, FLS), the
// held torque k_d η q̇_rx + k_b q_rx + force + Ξ̂ with kv = k_d + B and kp = k_b, the
// force-term signs (leader −α, follower +1), the "on"/"off" overrides and the η modes.
// Then Theorem 1 (control::theorem1_bound, control::check_channel) for the paper's numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <tuple>

#include "teleop/control/controller.hpp"
#include "teleop/control/fuzzy_system.hpp"
#include "teleop/control/stability.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "teleop/util/error.hpp"

namespace {

using namespace teleop::control;
using teleop::control::Vector;

// What the table of docs/controllers.md §2 says, written independently of the library.
struct TableRow {
  bool kd_zero;  // p_d: k_d = 0
  enum Eta { kOne, kGamma, kConfig } eta;
  bool force_terms;  // "auto" resolution
  bool fls;
};

TableRow table(ControllerType t) {
  switch (t) {
    case ControllerType::kPD:
      return {true, TableRow::kOne, false, false};
    case ControllerType::kPdD:
      return {false, TableRow::kOne, false, false};
    case ControllerType::kPdDGamma:
      return {false, TableRow::kGamma, false, false};
    case ControllerType::kPdDE:
      return {false, TableRow::kConfig, true, false};
    case ControllerType::kAfpdD:
      return {false, TableRow::kConfig, true, true};
  }
  return {};
}

ControllerParams base_params(ControllerType t) {
  ControllerParams p;
  p.type = t;
  p.kd = 5.0;
  p.kb = 10.0;
  p.B = 25.0;
  p.eta_mode = EtaMode::kConstant;
  p.eta_value = 0.7;
  p.force_terms = ForceTerms::kAuto;
  p.force_feedback_gain = 0.6;  // α ≠ 1 so that a missing α shows
  return p;
}

// One tick's inputs, owned (ControlInputs holds pointers).
struct Tick {
  Vector q{2}, qd{2}, q_rx{2}, qd_rx{2}, jt{2};
  ControlInputs in;
  Tick() {
    q << 0.4, 1.2;
    qd << -0.3, 0.8;
    q_rx << 0.25, 0.95;
    qd_rx << 1.1, -0.6;
    jt << 0.35, -0.15;
    in.q = &q;
    in.qd = &qd;
    in.q_rx = &q_rx;
    in.qd_rx = &qd_rx;
    in.jt_measured_force = &jt;
    in.delay_rate_true = 0.36;        // γ = sqrt(1 − 0.36) = 0.8
    in.delay_rate_estimated = -0.19;  // sqrt(1.19): distinguishable from the true rate
    in.period = 1e-3;
  }
  Tick(const Tick&) = delete;
};

using Param = std::tuple<ControllerType, Role>;

class ControllerTable : public ::testing::TestWithParam<Param> {
 protected:
  ControllerType type() const { return std::get<0>(GetParam()); }
  Role role() const { return std::get<1>(GetParam()); }
  double expected_kd(const ControllerParams& p) const { return table(type()).kd_zero ? 0.0 : p.kd; }
  double expected_eta(const ControllerParams& p, const ControlInputs& in) const {
    switch (table(type()).eta) {
      case TableRow::kOne:
        return 1.0;
      case TableRow::kGamma:
        return std::sqrt(1.0 - in.delay_rate_true);
      case TableRow::kConfig:
        return p.eta_value;
    }
    return 0.0;
  }
  // The force term of τ: +Jᵀ F̂_e at the follower, Jᵀ F_h^* = −α Jᵀ F̂_e^d at the leader.
  Vector force_term(const ControllerParams& p, const Vector& jt) const {
    return role() == Role::kFollower ? Vector(jt) : Vector(-p.force_feedback_gain * jt);
  }
};

TEST_P(ControllerTable, FactoryResolvesTheTable) {
  const ControllerParams p = base_params(type());
  auto c = make_controller(role(), 2, p);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->type(), type());
  EXPECT_EQ(c->params().kd, p.kd);
  EXPECT_EQ(c->force_terms_on(), table(type()).force_terms);
  EXPECT_EQ(c->fuzzy() != nullptr, table(type()).fls);
  if (c->fuzzy()) {
    EXPECT_EQ(c->fuzzy()->dof(), 2);
    EXPECT_EQ(c->fuzzy()->rules(), p.fls.sets_per_input * p.fls.sets_per_input);
  }
  const auto* pdd = dynamic_cast<const PddController*>(c.get());
  ASSERT_NE(pdd, nullptr);
  EXPECT_EQ(pdd->effective_kd(), expected_kd(p));
}

// τ_held = k_d η q̇_rx + k_b q_rx + [force terms] + [Ξ̂], kv = k_d + B, kp = k_b. The
// first tick of afpd_d has Ξ̂ = 0 (Θ starts at 0); the test below covers Ξ̂ ≠ 0.
// Tolerance 1e-15 relative: a handful of roundings on O(10) numbers.
TEST_P(ControllerTable, HeldTorqueFormula) {
  const ControllerParams p = base_params(type());
  auto c = make_controller(role(), 2, p);
  Tick t;
  ControlOutputs out;
  out.resize(2);
  c->compute(t.in, out);
  const double kd = expected_kd(p), eta = expected_eta(p, t.in);
  EXPECT_NEAR(out.eta, eta, 1e-15);
  EXPECT_EQ(out.kv, kd + p.B);
  EXPECT_EQ(out.kp, p.kb);
  Vector expected = kd * eta * t.qd_rx + p.kb * t.q_rx;
  if (table(type()).force_terms) expected += force_term(p, t.jt);
  EXPECT_EQ(out.xi, Vector::Zero(2));
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(out.tau_held[k], expected[k], 1e-14) << "joint " << k;
}

// A second tick of the same controller: the held torque minus the coupling and force
// terms is exactly the reported Ξ̂, which is non-zero only for afpd_d.
TEST_P(ControllerTable, FlsTermOnlyForAfpdD) {
  const ControllerParams p = base_params(type());
  auto c = make_controller(role(), 2, p);
  Tick t;
  ControlOutputs out;
  out.resize(2);
  c->compute(t.in, out);
  t.q_rx << 0.3, 1.0;  // move the remote state a little
  c->compute(t.in, out);
  Vector coupling = expected_kd(p) * expected_eta(p, t.in) * t.qd_rx + p.kb * t.q_rx;
  if (table(type()).force_terms) coupling += force_term(p, t.jt);
  if (table(type()).fls) {
    EXPECT_GT(out.xi.cwiseAbs().minCoeff(), 1e-6) << "Θ was updated by the first tick";
  } else {
    EXPECT_EQ(out.xi, Vector::Zero(2));
  }
  for (int k = 0; k < 2; ++k)
    EXPECT_NEAR(out.tau_held[k] - coupling[k], out.xi[k], 1e-13) << "joint " << k;
}

// "on" and "off" override the table's force terms for every type, with the role's sign.
TEST_P(ControllerTable, ForceTermOverrides) {
  for (ForceTerms ft : {ForceTerms::kAuto, ForceTerms::kOn, ForceTerms::kOff}) {
    ControllerParams p = base_params(type());
    p.force_terms = ft;
    const bool on = ft == ForceTerms::kAuto ? table(type()).force_terms : ft == ForceTerms::kOn;
    auto with = make_controller(role(), 2, p);
    auto without = make_controller(role(), 2, p);
    EXPECT_EQ(with->force_terms_on(), on);
    Tick a, b;
    b.jt.setZero();  // same tick without a measured force
    ControlOutputs oa, ob;
    oa.resize(2);
    ob.resize(2);
    with->compute(a.in, oa);
    without->compute(b.in, ob);
    const Vector diff = oa.tau_held - ob.tau_held;
    const Vector expected = on ? force_term(p, a.jt) : Vector(Vector::Zero(2));
    for (int k = 0; k < 2; ++k)
      EXPECT_NEAR(diff[k], expected[k], 1e-14)
          << "force_terms " << static_cast<int>(ft) << ", joint " << k;
  }
}

// η "estimated": sqrt(1 − clamp(ḋ̂, −μ, μ)) for pd_d_e and afpd_d; the other types keep
// their own η (1, or γ of the true rate) whatever the config's η mode.
TEST_P(ControllerTable, EtaEstimatedMode) {
  ControllerParams p = base_params(type());
  p.eta_mode = EtaMode::kEstimated;
  p.eta_mu = 0.5;
  p.eta_cutoff_hz = 1.0;
  auto c = make_controller(role(), 2, p);
  for (double est : {0.3, -0.2, 0.0, 0.9, -0.9, 0.5, -0.5}) {
    Tick t;
    t.in.delay_rate_estimated = est;
    t.in.delay_rate_true = 0.19;  // must not matter for the estimated mode
    ControlOutputs out;
    out.resize(2);
    c->compute(t.in, out);
    double eta = 0.0;
    switch (table(type()).eta) {
      case TableRow::kOne:
        eta = 1.0;
        break;
      case TableRow::kGamma:
        eta = std::sqrt(1.0 - 0.19);
        break;
      case TableRow::kConfig:
        eta = std::sqrt(1.0 - std::min(0.5, std::max(-0.5, est)));
        break;
    }
    EXPECT_NEAR(out.eta, eta, 1e-15) << "estimated rate " << est;
    const double kd = expected_kd(p);
    if (kd > 0)
      for (int k = 0; k < 2; ++k) {
        Vector expected = kd * eta * t.qd_rx + p.kb * t.q_rx;
        if (table(type()).force_terms) expected += force_term(p, t.jt);
        EXPECT_NEAR(out.tau_held[k], expected[k] + out.xi[k], 1e-13) << "rate " << est;
      }
  }
}

std::string param_name(const ::testing::TestParamInfo<Param>& i) {
  return std::string(controller_type_name(std::get<0>(i.param))) + "_" +
         role_name(std::get<1>(i.param));
}

INSTANTIATE_TEST_SUITE_P(AllTypes, ControllerTable,
                         ::testing::Combine(::testing::ValuesIn(all_controller_types()),
                                            ::testing::Values(Role::kLeader, Role::kFollower)),
                         param_name);

// ---------------------------------------------------------------------------------------

TEST(ControllerTypes, NamesRoundTrip) {
  ASSERT_EQ(all_controller_types().size(), 5u);
  const char* names[] = {"p_d", "pd_d", "pd_d_gamma", "pd_d_e", "afpd_d"};
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_STREQ(controller_type_name(all_controller_types()[i]), names[i]);
    EXPECT_EQ(parse_controller_type(names[i]), all_controller_types()[i]);
  }
  EXPECT_FALSE(parse_controller_type("foo").has_value());
  EXPECT_FALSE(parse_controller_type("PD_D").has_value());
}

TEST(PddController, RejectsNoJoints) {
  EXPECT_THROW(PddController(Role::kLeader, 0, base_params(ControllerType::kPdD)),
               teleop::InputError);
}

// pd_d_gamma: γ = sqrt(1 − ḋ) of the true rate when the simulator knows it, of the
// estimated one when it does not (NaN, the distributed run).
TEST(PddController, GammaFallsBackToEstimatedRate) {
  auto c = make_controller(Role::kFollower, 2, base_params(ControllerType::kPdDGamma));
  Tick t;
  ControlOutputs out;
  out.resize(2);
  t.in.delay_rate_true = std::numeric_limits<double>::quiet_NaN();
  t.in.delay_rate_estimated = 0.51;
  c->compute(t.in, out);
  EXPECT_NEAR(out.eta, 0.7, 1e-15);
  t.in.delay_rate_true = -0.44;
  c->compute(t.in, out);
  EXPECT_NEAR(out.eta, 1.2, 1e-15);
}

// afpd_d's Ξ̂ is the FLS of docs/controllers.md §4–5 fed with the error law: a stand-alone
// FuzzyCompensator given the same inputs and e reproduces it bitwise (same code path)
// or to 1e-15; for "tracking" e = (η q̇_rx − q̇) + λ (q_rx − q), for "lyapunov" e = −q̇.
TEST(AfpdD, FlsTermFollowsTheErrorLaw) {
  for (AdaptationLaw law : {AdaptationLaw::kTracking, AdaptationLaw::kLyapunov}) {
    ControllerParams p = base_params(ControllerType::kAfpdD);
    p.fls.law = law;
    p.fls.lambda = 1.7;
    p.fls.gamma1 = 30.0;
    p.fls.gamma2 = 11.0;
    auto c = make_controller(Role::kLeader, 2, p);
    FuzzyCompensator ref(2, p.fls);
    Tick t;
    ControlOutputs out;
    out.resize(2);
    Vector xi_ref(2);
    for (int tick = 0; tick < 3; ++tick) {
      t.q_rx[0] += 0.05;
      t.qd[1] -= 0.1;
      c->compute(t.in, out);
      const Vector e = law == AdaptationLaw::kTracking
                           ? Vector((p.eta_value * t.qd_rx - t.qd) + p.fls.lambda * (t.q_rx - t.q))
                           : Vector(-t.qd);
      ref.step(t.qd_rx, t.q_rx, t.qd, t.q, e, t.in.period, xi_ref);
      for (int k = 0; k < 2; ++k)
        EXPECT_NEAR(out.xi[k], xi_ref[k], 1e-15 + 1e-13 * std::fabs(xi_ref[k]))
            << "law " << static_cast<int>(law) << ", tick " << tick << ", joint " << k;
    }
    EXPECT_GT(out.xi.cwiseAbs().minCoeff(), 1e-6);
  }
}

// The two laws differ (so the test above cannot pass by ignoring the law).
TEST(AfpdD, LawsGiveDifferentTerms) {
  ControllerParams pt = base_params(ControllerType::kAfpdD), pl = pt;
  pl.fls.law = AdaptationLaw::kLyapunov;
  auto ct = make_controller(Role::kFollower, 2, pt);
  auto cl = make_controller(Role::kFollower, 2, pl);
  Tick t;
  ControlOutputs ot, ol;
  ot.resize(2);
  ol.resize(2);
  for (int i = 0; i < 2; ++i) {
    ct->compute(t.in, ot);
    cl->compute(t.in, ol);
  }
  EXPECT_GT((ot.xi - ol.xi).cwiseAbs().maxCoeff(), 1e-6);
}

// The η estimator: a delay growing at 0.4 s/s measured every 1 ms converges to ḋ̂ = 0.4
// (first-order low-pass at 1 Hz: after 5 s the lag is e^{−2π·5} ≈ 2e-14 of the step).
TEST(DelayRateEstimator, ConvergesToTheRateOfARamp) {
  DelayRateEstimator est(1.0);
  double r = 0.0;
  for (int k = 0; k <= 5000; ++k) r = est.update(k * 1e-3, 0.2 + 0.4 * k * 1e-3);
  EXPECT_NEAR(r, 0.4, 1e-9);
  EXPECT_EQ(est.value(), r);
  est.reset();
  EXPECT_EQ(est.value(), 0.0);
}

// ---------------------------------------------------------------------------------------
// Theorem 1 (paper eq. 18; eq. 19 for pd_d_gamma), docs/controllers.md §6, with the paper's
// numbers k_d = 5, k_b = 10, B = 25, η = 0.7, μ = 0.5:
//   afpd_d, pd_d_e: 0.8 (2 − 25·0.49/(400·0.5)) = 1.551
//   p_d (k_d = 0):  0.8 · 1.5 = 1.2;  pd_d (η = 1): 0.8 (2 − 25/200) = 1.5
//   pd_d_gamma:     0.8 (2 − 25/400) = 1.55
// 1e-12: a few roundings on O(1) numbers.

TEST(Theorem1, PaperBounds) {
  using teleop::control::theorem1_bound;
  const ControllerParams p = base_params(ControllerType::kAfpdD);
  EXPECT_NEAR(theorem1_bound(ControllerType::kAfpdD, p, 0.5), 1.551, 1e-12);
  EXPECT_NEAR(theorem1_bound(ControllerType::kPdDE, p, 0.5), 1.551, 1e-12);
  EXPECT_NEAR(theorem1_bound(ControllerType::kPD, p, 0.5), 1.2, 1e-12);
  EXPECT_NEAR(theorem1_bound(ControllerType::kPdD, p, 0.5), 1.5, 1e-12);
  EXPECT_NEAR(theorem1_bound(ControllerType::kPdDGamma, p, 0.5), 1.55, 1e-12);
}

TEST(Theorem1, BoundDependsOnMuAndEtaMode) {
  using teleop::control::theorem1_bound;
  ControllerParams p = base_params(ControllerType::kAfpdD);
  // μ = 0.75: 0.8 (2 − 12.25/(400·0.25)) = 1.502. pd_d_gamma (eq. 19) has no μ.
  EXPECT_NEAR(theorem1_bound(ControllerType::kAfpdD, p, 0.75), 1.502, 1e-12);
  EXPECT_NEAR(theorem1_bound(ControllerType::kPdDGamma, p, 0.75), 1.55, 1e-12);
  // η "estimated": worst case η² = 1 + μ_η = 1.5 → 0.8 (2 − 37.5/200) = 1.45.
  p.eta_mode = EtaMode::kEstimated;
  p.eta_mu = 0.5;
  EXPECT_NEAR(theorem1_bound(ControllerType::kAfpdD, p, 0.5), 1.45, 1e-12);
}

// The paper's delay d(t) = 1 + 0.2 sin 2t + 0.3 cos t sampled at the 30 001 ticks:
// d_max = 1.4343105 s (the continuous maximum is 1.43431051; sampling at 1 ms loses
// ~5e-11 s) and max |ḋ| = 0.7 at t = π/2 (sampled: 0.6999999997). Tolerance 1e-6.
// Theorem 1 is not satisfied because max |ḋ| > μ = 0.5, although d_max < 1.551.
TEST(Theorem1, PaperChannelViolatesMu) {
  const teleop::delay::SinesDelay d(1.0, {{0.2, 2.0, 0.0}, {0.3, 1.0, 1.5707963267948966}});
  const ControllerParams p = base_params(ControllerType::kAfpdD);
  const double bound = teleop::control::theorem1_bound(ControllerType::kAfpdD, p, 0.5);
  const auto c = teleop::control::check_channel(d, bound, 0.5, 30000, 1e-3);
  EXPECT_EQ(c.bound, bound);
  EXPECT_NEAR(c.d_max, 1.4343105, 1e-6);
  EXPECT_NEAR(c.ddot_max, 0.7, 1e-6);
  EXPECT_FALSE(c.satisfied);
  EXPECT_NE(c.reason.find("mu"), std::string::npos) << c.reason;
  EXPECT_EQ(c.reason.find("bound"), std::string::npos) << "d_max < bound holds: " << c.reason;
  // With μ = 0.75 both conditions hold (bound 1.502 > 1.434, 0.7 ≤ 0.75).
  const double b75 = teleop::control::theorem1_bound(ControllerType::kAfpdD, p, 0.75);
  const auto ok = teleop::control::check_channel(d, b75, 0.75, 30000, 1e-3);
  EXPECT_TRUE(ok.satisfied) << ok.reason;
  EXPECT_TRUE(ok.reason.empty());
  // A delay beyond the bound is reported as such.
  const teleop::delay::ConstantDelay big(1.6);
  const auto late = teleop::control::check_channel(big, bound, 0.5, 100, 1e-3);
  EXPECT_FALSE(late.satisfied);
  EXPECT_EQ(late.d_max, 1.6);
  EXPECT_EQ(late.ddot_max, 0.0);
  EXPECT_NE(late.reason.find("bound"), std::string::npos) << late.reason;
}

}  // namespace
