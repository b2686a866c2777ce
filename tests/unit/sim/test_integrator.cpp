// The batch simulator's two-lane planar2 RK4 (common/src/sim/planar2_rk4.cpp) against the
// generic stepper, and the lanes against each other.
//
// - The generic stepper runs for the `planar` chain model (n = 2 equals planar2 to
//   round-off, test_models.cpp), so a scenario with both robots as `planar` is integrated
//   by the generic code and the same scenario with `planar2` by the two-lane kernel. The
//   closed loops are damped, so round-off stays round-off: measured max |Δq| over 10 s is
//   ~1e-15 rad; tolerance 1e-9. A wrong sign or a lost term in the kernel (a Coriolis
//   term, the wall's damping, the operator's reference) moves the joints by 1e-5 rad or more.
// - Integrating the two plants in one pass (lanes 0 and 1) must give bitwise the numbers of
//   integrating each on its own (both lanes the same plant): lanes must not mix.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/env/operator_model.hpp"
#include "teleop/sim/simulation.hpp"
#include "teleop/sim/trajectory_log.hpp"

namespace {

using namespace teleop;

config::Scenario paper(std::vector<std::string> sets) {
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json", sets);
}

struct Env {
  const char* name;
  std::vector<std::string> sets;
};

class KernelVersusGeneric : public ::testing::TestWithParam<Env> {};

TEST_P(KernelVersusGeneric, SameTrajectories) {
  std::vector<std::string> sets = GetParam().sets;
  sets.push_back("duration=10");
  const config::Scenario fast = paper(sets);
  sets.push_back("leader.robot.model=planar");
  sets.push_back("follower.robot.model=planar");
  const config::Scenario generic = paper(sets);
  for (control::ControllerType type :
       {control::ControllerType::kPdD, control::ControllerType::kAfpdD}) {
    const sim::SimulationResult a =
        config::make_simulation(fast, control::controller_type_name(type)).run(true);
    const sim::SimulationResult b =
        config::make_simulation(generic, control::controller_type_name(type)).run(true);
    ASSERT_TRUE(a.log && b.log);
    ASSERT_EQ(a.log->rows(), b.log->rows());
    const sim::Columns& c = a.log->columns();
    double max_dq = 0.0, max_force = 0.0, moved = 0.0;
    for (size_t k = 0; k < a.log->rows(); ++k) {
      const double* ra = a.log->row(k);
      const double* rb = b.log->row(k);
      for (int i = 0; i < 2; ++i) {
        for (int col : {c.ql + i, c.qf + i, c.dql + i, c.dqf + i})
          max_dq = std::max(max_dq, std::fabs(ra[col] - rb[col]));
        moved = std::max(moved, std::fabs(ra[c.qf + i] - a.log->row(0)[c.qf + i]));
      }
      max_force = std::max(max_force, std::fabs(ra[c.fe] - rb[c.fe]));
    }
    EXPECT_GT(moved, 0.1) << "the follower should move";
    EXPECT_LE(max_dq, 1e-9) << GetParam().name << " " << control::controller_type_name(type);
    EXPECT_LE(max_force, 1e-8) << GetParam().name << " " << control::controller_type_name(type);
    if (std::string(GetParam().name) != "none") {
      EXPECT_GT(a.metrics.max_contact_force, 0.01) << "the follower should touch the wall";
    }
    std::printf("%s %s: max |dq| %.3g, max |dFe| %.3g\n", GetParam().name,
                control::controller_type_name(type), max_dq, max_force);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Environments, KernelVersusGeneric,
    ::testing::Values(
        Env{"wall_x", {}},
        // A wall normal to y below the follower's start (y ≈ 0.40 m): contact from t = 0.
        Env{"wall_y", {R"(environment={"type":"wall","axis":1,"position":0.3,"K":20,"B":5})"}},
        Env{"none", {R"(environment={"type":"none"})"}}),
    [](const ::testing::TestParamInfo<Env>& i) { return std::string(i.param.name); });

TEST(TwoLaneKernel, PairEqualsSeparateIntegration) {
  const config::Scenario s = paper({});
  const auto type = control::ControllerType::kAfpdD;
  auto l1 = config::make_endpoint(s, control::Role::kLeader, control::controller_type_name(type));
  auto f1 = config::make_endpoint(s, control::Role::kFollower, control::controller_type_name(type));
  auto l2 = config::make_endpoint(s, control::Role::kLeader, control::controller_type_name(type));
  auto f2 = config::make_endpoint(s, control::Role::kFollower, control::controller_type_name(type));
  sim::StateSample ml, mf, junk;
  ml.resize(2);
  mf.resize(2);
  junk.resize(2);
  const double h = s.control_period;
  for (long k = 0; k < 3000; ++k) {
    const double t = static_cast<double>(k) * h;
    // Zero delay: each side sees the other's sample of this tick.
    l1->measure(k, t, ml);
    f1->measure(k, t, mf);
    l2->measure(k, t, junk);
    f2->measure(k, t, junk);
    l1->control(mf, 0.0, 0.0);
    f1->control(ml, 0.0, 0.0);
    l2->control(mf, 0.0, 0.0);
    f2->control(ml, 0.0, 0.0);
    sim::Endpoint::integrate_pair(*l1, *f1, t);
    l2->integrate(t);
    f2->integrate(t);
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(l1->q()[i], l2->q()[i]) << "tick " << k;
      ASSERT_EQ(l1->qd()[i], l2->qd()[i]) << "tick " << k;
      ASSERT_EQ(f1->q()[i], f2->q()[i]) << "tick " << k;
      ASSERT_EQ(f1->qd()[i], f2->qd()[i]) << "tick " << k;
    }
  }
  EXPECT_GT(f1->true_force(), 0.0) << "in contact by 3 s";
}

// The operator's reference on the stage-time grid: rotations of sin/cos of ω t0 against
// the direct formula. Values are O(1); measured max error 2e-16 over 30 s.
TEST(SineReference, GridMatchesDirectEvaluation) {
  Eigen::VectorXd off(2), amp(2);
  off << 0.4, 1.2;
  amp << 0.3, -0.3;
  env::SineReference grid(off, amp, 0.8), direct(off, amp, 0.8);
  const int count = 11;
  const double step = 1e-4;
  std::vector<double> out(static_cast<size_t>(count) * 2);
  double max_err = 0.0;
  for (long k = 0; k < 30000; ++k) {
    const double t0 = static_cast<double>(k) * 1e-3;
    grid.eval_grid(t0, step, count, out.data());
    for (int j = 0; j < count; ++j) {
      const double t = t0 + j * step;
      for (int i = 0; i < 2; ++i) {
        const double want = off[i] + amp[i] * std::sin(0.8 * t);
        max_err = std::max(max_err, std::fabs(out[static_cast<size_t>(2 * j + i)] - want));
      }
    }
  }
  EXPECT_LE(max_err, 1e-14);
}

}  // namespace
