// Property tests of the robot models (docs/models.md §2–3; docs/conventions.md, "Tests"):
// M = Mᵀ > 0, Ṁ − 2C skew-symmetric, C q̇ from the Euler–Lagrange equations, G = ∇U, the
// tick API against the analysis API, J against finite differences of the forward
// kinematics, PlanarChain(n = 2) against Planar2, energy conservation of the free arm, and
// AngleTrig against libm. Every random quantity comes from a seeded std::mt19937.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cfloat>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/control/controller.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/model/planar_chain.hpp"
#include "teleop/model/trig.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/util/error.hpp"
#include "urdf_support.hpp"

namespace {

using teleop::model::AngleTrig;
using teleop::model::Jacobian;
using teleop::model::Matrix;
using teleop::model::Planar2;
using teleop::model::PlanarChain;
using teleop::model::PlanarParams;
using teleop::model::RobotModel;
using teleop::model::Vector;
using teleop::model::Vector2;
using teleop::model::Vector3;

constexpr double kPi = 3.141592653589793;
constexpr int kSamples = 300;  // random states per property and model

PlanarParams paper_leader() {
  PlanarParams p;
  p.m = Vector2(0.12, 0.14);
  p.I = Vector2(0.01, 0.02);
  p.l = Vector2(0.3, 0.3);
  p.gravity = 9.81;
  return p;
}

PlanarParams paper_follower() {
  PlanarParams p;
  p.m = Vector2(0.23, 0.46);
  p.I = Vector2(0.03, 0.03);
  p.l = Vector2(0.3, 0.3);
  p.gravity = 9.81;
  return p;
}

using teleop::testing::random_chain;
using teleop::testing::random_vector;

struct ModelCase {
  std::string name;
  std::function<std::unique_ptr<RobotModel>()> make;
  bool planar = true;  // the planar conventions (q = 0 up, +q towards +x) apply
};

/// The planar arm p as a URDF (tests/support/urdf_support.hpp) through KDL, gravity along −y.
std::unique_ptr<RobotModel> kdl_planar(const PlanarParams& p, const std::string& stem) {
  teleop::model::UrdfParams u;
  u.file = teleop::testing::write_temp_file(stem + ".urdf", teleop::testing::planar_urdf(p));
  u.base_link = "base";
  u.tool_link = "tool";
  u.gravity = teleop::model::Vector3(0.0, -p.gravity, 0.0);
  return std::make_unique<teleop::model::KdlChain>(u);
}

/// The Franka Panda of config/robots/panda_cutting.urdf (docs/models.md §10).
std::unique_ptr<RobotModel> kdl_panda() {
  teleop::model::UrdfParams u;
  u.file = std::string(TELEOP_SOURCE_DIR) + "/config/robots/panda_cutting.urdf";
  u.base_link = "panda_link0";
  u.tool_link = "cutting_head";
  return std::make_unique<teleop::model::KdlChain>(u);
}

void PrintTo(const ModelCase& c, std::ostream* os) { *os << c.name; }

std::vector<ModelCase> model_cases() {
  return {
      {"Planar2Leader", [] { return std::make_unique<Planar2>(paper_leader()); }},
      {"Planar2Follower", [] { return std::make_unique<Planar2>(paper_follower()); }},
      {"Chain1", [] { return std::make_unique<PlanarChain>(random_chain(1, 101)); }},
      {"Chain2", [] { return std::make_unique<PlanarChain>(random_chain(2, 102)); }},
      {"Chain3", [] { return std::make_unique<PlanarChain>(random_chain(3, 103)); }},
      {"Chain7", [] { return std::make_unique<PlanarChain>(random_chain(7, 107)); }},
      // The same properties of the URDF models through KDL (docs/models.md §8).
      {"UrdfPlanar2", [] { return kdl_planar(paper_follower(), "planar2"); }},
      {"UrdfChain7", [] { return kdl_planar(random_chain(7, 107), "chain7"); }},
      {"UrdfPanda", [] { return kdl_panda(); }, false},
  };
}

double max_abs(const Matrix& m) { return m.cwiseAbs().maxCoeff(); }

/// Central-difference Jacobian of the forward kinematics (tick API).
Jacobian fd_jacobian(RobotModel& r, const Vector& q, double eps) {
  const int n = r.dof();
  Jacobian j(3, n);
  for (int i = 0; i < n; ++i) {
    Vector qp = q, qm = q;
    qp[i] += eps;
    qm[i] -= eps;
    j.col(i) = (r.forward_kinematics(qp) - r.forward_kinematics(qm)) / (2.0 * eps);
  }
  return j;
}

/// Ṁ along q̇ by central differences: (M(q + ε q̇) − M(q − ε q̇)) / 2ε.
Matrix fd_mdot(const RobotModel& r, const Vector& q, const Vector& qd, double eps) {
  return (r.mass_matrix(q + eps * qd) - r.mass_matrix(q - eps * qd)) / (2.0 * eps);
}

class ModelProperties : public ::testing::TestWithParam<ModelCase> {
 protected:
  void SetUp() override {
    robot_ = GetParam().make();
    n_ = robot_->dof();
  }
  // The arm's reach (m), the length scale of the kinematic tolerances.
  double reach() const {
    Vector zero = Vector::Zero(n_);
    return robot_->forward_kinematics(zero).norm();  // q = 0: straight up, full reach
  }
  std::unique_ptr<RobotModel> robot_;
  int n_ = 0;
};

TEST_P(ModelProperties, MassMatrixSymmetricPositiveDefinite) {
  std::mt19937 rng(1);
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    const Matrix m = robot_->mass_matrix(q);
    ASSERT_EQ(m.rows(), n_);
    ASSERT_EQ(m.cols(), n_);
    // Symmetric up to the round-off of summing J_kᵀJ_k products in a different order.
    EXPECT_LE(max_abs(m - m.transpose()), 1e-14 * max_abs(m)) << "q = " << q.transpose();
    Eigen::LLT<Matrix> llt(m);
    EXPECT_EQ(llt.info(), Eigen::Success) << "q = " << q.transpose();
    Eigen::SelfAdjointEigenSolver<Matrix> eig(m);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << "q = " << q.transpose();
  }
}

// Property 2: Ṁ − 2C is skew-symmetric. Ṁ by central differences with ε = 1e-6: the
// truncation error is ~ε²‖q̇‖³‖M‖ ≈ 1e-11‖M‖ and the round-off ~1e-16‖M‖/ε ≈ 1e-10‖M‖
// (measured ≤ 8e-10 of ‖M‖‖q̇‖), so the tolerance is 1e-8 of the natural size ‖M‖‖q̇‖;
// a wrong Coriolis term (the paper's slips are O(b q̇), ≥ 1e-2 of that size) fails.
TEST_P(ModelProperties, MdotMinusTwoCIsSkewSymmetric) {
  std::mt19937 rng(2);
  const double eps = 1e-6;
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    const Vector qd = random_vector(rng, n_, -3.0, 3.0);
    const Matrix mdot = fd_mdot(*robot_, q, qd, eps);
    const Matrix c = robot_->coriolis_matrix(q, qd);
    const Matrix nmat = mdot - 2.0 * c;
    const double scale = max_abs(robot_->mass_matrix(q)) * std::max(1.0, qd.cwiseAbs().maxCoeff());
    EXPECT_LE(max_abs(nmat + nmat.transpose()), 1e-8 * scale)
        << "q = " << q.transpose() << ", qd = " << qd.transpose();
  }
}

// Skew-symmetry alone admits C + S for any skew S; the Euler–Lagrange equations fix the
// vector C q̇ = Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q. Both derivatives by central differences (ε = 1e-6,
// same error budget as above, times one more ‖q̇‖).
TEST_P(ModelProperties, CoriolisVectorMatchesEulerLagrange) {
  std::mt19937 rng(3);
  const double eps = 1e-6;
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    const Vector qd = random_vector(rng, n_, -3.0, 3.0);
    Vector dT(n_);  // ∂(q̇ᵀ M q̇)/∂q_i
    for (int i = 0; i < n_; ++i) {
      Vector qp = q, qm = q;
      qp[i] += eps;
      qm[i] -= eps;
      dT[i] = (qd.dot(robot_->mass_matrix(qp) * qd) - qd.dot(robot_->mass_matrix(qm) * qd)) /
              (2.0 * eps);
    }
    const Vector expected = fd_mdot(*robot_, q, qd, eps) * qd - 0.5 * dT;
    const Vector cqd = robot_->coriolis_matrix(q, qd) * qd;
    const double v = std::max(1.0, qd.cwiseAbs().maxCoeff());
    const double scale = max_abs(robot_->mass_matrix(q)) * v * v;
    EXPECT_LE((cqd - expected).cwiseAbs().maxCoeff(), 1e-8 * scale)
        << "q = " << q.transpose() << ", qd = " << qd.transpose();
  }
}

// G = ∂U/∂q. Central differences with ε = 1e-6: round-off ~1e-16 U/ε ≈ 1e-10 of the
// potential scale m g L, truncation ~ε² ≈ 1e-12 of it; tolerance 1e-8 of m g L.
TEST_P(ModelProperties, GravityIsGradientOfPotential) {
  std::mt19937 rng(4);
  const double eps = 1e-6;
  // m g L scale from the potential at the top (q = 0 is straight up): U(0) = g Σ m_k y_k.
  const double scale = std::fabs(robot_->potential_energy(Vector::Zero(n_)));
  ASSERT_GT(scale, 0.0);
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    Vector grad(n_);
    for (int i = 0; i < n_; ++i) {
      Vector qp = q, qm = q;
      qp[i] += eps;
      qm[i] -= eps;
      grad[i] = (robot_->potential_energy(qp) - robot_->potential_energy(qm)) / (2.0 * eps);
    }
    const Vector g = robot_->gravity_at(q);
    EXPECT_LE((g - grad).cwiseAbs().maxCoeff(), 1e-8 * scale) << "q = " << q.transpose();
  }
}

// The tick API's forward dynamics (closed form for Planar2, the articulated-body
// algorithm for PlanarChain) against M⁻¹(τ − C q̇ − G) from the analysis API. Compared
// as the residual M q̈ − (τ − C q̇ − G), which does not amplify round-off by cond(M):
// 1e-13 of the size of the terms (measured ≤ 4e-16 up to n = 7; a few dozen flops deep).
TEST_P(ModelProperties, ForwardDynamicsMatchesAnalysisApi) {
  std::mt19937 rng(5);
  Vector qdd(n_);
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    const Vector qd = random_vector(rng, n_, -3.0, 3.0);
    const Vector tau = random_vector(rng, n_, -2.0, 2.0);
    robot_->update(q, qd);
    robot_->forward_dynamics(tau, qdd);
    const Matrix m = robot_->mass_matrix(q);
    const Vector cqd = robot_->coriolis_matrix(q, qd) * qd;
    const Vector g = robot_->gravity_at(q);
    const Vector rhs = tau - cqd - g;
    const double scale = max_abs(m) * qdd.cwiseAbs().maxCoeff() + tau.cwiseAbs().maxCoeff() +
                         cqd.cwiseAbs().maxCoeff() + g.cwiseAbs().maxCoeff();
    EXPECT_LE((m * qdd - rhs).cwiseAbs().maxCoeff(), 1e-13 * scale)
        << "q = " << q.transpose() << ", qd = " << qd.transpose();
    // The convenience wrapper is the same computation.
    const Vector qdd2 = robot_->forward_dynamics_at(q, qd, tau);
    EXPECT_LE((qdd2 - qdd).cwiseAbs().maxCoeff(), 1e-12 * qdd.cwiseAbs().maxCoeff());
  }
}

// J against central differences of the forward kinematics (ε = 1e-6: round-off ~1e-16 L/ε
// = 1e-10 L, truncation ~ε² L ≈ 1e-12 L; tolerance 1e-8 L with L the reach).
TEST_P(ModelProperties, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(6);
  const double L = reach();
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    const Jacobian jfd = fd_jacobian(*robot_, q, 1e-6);
    const Jacobian j = robot_->jacobian(q);
    EXPECT_LE(max_abs(j - jfd), 1e-8 * L) << "q = " << q.transpose();
  }
}

// ee_velocity = J q̇ and jacobian_transpose_times(f) = Jᵀ f, with J from finite
// differences (independent of the code under test); same 1e-8 budget, times |q̇| or |f|.
TEST_P(ModelProperties, TickKinematicsMatchJacobian) {
  std::mt19937 rng(7);
  const double L = reach();
  Vector tau(n_);
  for (int s = 0; s < kSamples; ++s) {
    const Vector q = random_vector(rng, n_, -kPi, kPi);
    const Vector qd = random_vector(rng, n_, -3.0, 3.0);
    const Vector3 f = Vector3(random_vector(rng, 3, -5.0, 5.0));
    const Jacobian jfd = fd_jacobian(*robot_, q, 1e-6);
    robot_->update(q, qd);
    const Vector3 v = robot_->ee_velocity();
    robot_->jacobian_transpose_times(f, tau);
    EXPECT_LE((v - jfd * qd).cwiseAbs().maxCoeff(), 1e-8 * L * qd.cwiseAbs().sum())
        << "q = " << q.transpose();
    EXPECT_LE((tau - jfd.transpose() * f).cwiseAbs().maxCoeff(), 1e-8 * L * f.cwiseAbs().sum())
        << "q = " << q.transpose();
    // ee_position after update equals forward_kinematics of the same q (one state cache).
    robot_->update(q, qd);
    const Vector3 x = robot_->ee_position();
    EXPECT_LE((x - robot_->forward_kinematics(q)).cwiseAbs().maxCoeff(), 1e-15 * L);
  }
}

// q = 0 points the arm straight up (+y) and positive angles turn it towards +x.
TEST_P(ModelProperties, KinematicConventions) {
  if (!GetParam().planar) GTEST_SKIP() << "a spatial arm: the planar conventions do not apply";
  double total = 0.0;
  Vector zero = Vector::Zero(n_);
  const Vector3 up = robot_->forward_kinematics(zero);
  EXPECT_NEAR(up[0], 0.0, 1e-15);
  EXPECT_GT(up[1], 0.0);
  total = up[1];
  Vector q = Vector::Zero(n_);
  q[0] = kPi / 2;  // first joint a quarter turn: the whole arm along +x
  const Vector3 right = robot_->forward_kinematics(q);
  EXPECT_NEAR(right[0], total, 1e-12);
  EXPECT_NEAR(right[1], 0.0, 1e-12);
  // Gravity torque pulls an arm tilted towards +x further towards +x: G_1 = ∂U/∂q_1 < 0.
  q[0] = 0.3;
  EXPECT_LT(robot_->gravity_at(q)[0], 0.0);
}

/// Classical RK4 on q̈ = forward_dynamics(τ = 0) from (q0, q̇0): returns max |E(t) − E(0)|.
double rk4_energy_drift(RobotModel& r, Vector q, Vector qd, double dt, double duration,
                        double* final_q_change) {
  const int n = r.dof();
  const Vector zero = Vector::Zero(n);
  const Vector q0 = q;
  auto accel = [&](const Vector& qq, const Vector& vv, Vector& a) {
    r.update(qq, vv);
    r.forward_dynamics(zero, a);
  };
  auto energy = [&](const Vector& qq, const Vector& vv) {
    return r.kinetic_energy(qq, vv) + r.potential_energy(qq);
  };
  const double e0 = energy(q, qd);
  Vector k1v(n), k2v(n), k3v(n), k4v(n);
  double drift = 0.0;
  const long steps = std::lround(duration / dt);
  for (long s = 0; s < steps; ++s) {
    const Vector k1q = qd;
    accel(q, qd, k1v);
    const Vector k2q = qd + 0.5 * dt * k1v;
    accel(q + 0.5 * dt * k1q, k2q, k2v);
    const Vector k3q = qd + 0.5 * dt * k2v;
    accel(q + 0.5 * dt * k2q, k3q, k3v);
    const Vector k4q = qd + dt * k3v;
    accel(q + dt * k3q, k4q, k4v);
    q += (dt / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    qd += (dt / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    if (s % 50 == 0 || s + 1 == steps) drift = std::max(drift, std::fabs(energy(q, qd) - e0));
  }
  if (final_q_change) *final_q_change = (q - q0).cwiseAbs().maxCoeff();
  return drift;
}

// A free, undamped arm with gravity: E = T + U is conserved. RK4 at the simulator's
// sub-step (0.2 ms) for 10 s drifts by ≤ 1e-9 of the energy scale (m g L plus the initial
// kinetic energy) for these arms (up to 80 rad/s in the 7-link chain; 1e-12 for planar2);
// the tolerance is 1e-8. The same run at dt = 1 ms drifts 4e-7, and a wrong Coriolis
// term or a G that is not ∇U breaks conservation at the 1e-2 level.
TEST_P(ModelProperties, FreeArmConservesEnergyUnderRK4) {
  std::mt19937 rng(8);
  Vector q = random_vector(rng, n_, -1.0, 1.0);
  Vector qd = random_vector(rng, n_, -1.0, 1.0);
  if (n_ == 2) {  // the paper's start plus motion
    q << 0.4, 1.2;
    qd << 1.0, -1.0;
  }
  const double scale =
      std::fabs(robot_->potential_energy(Vector::Zero(n_))) + robot_->kinetic_energy(q, qd);
  double moved = 0.0;
  const double drift = rk4_energy_drift(*robot_, q, qd, 0.2e-3, 10.0, &moved);
  EXPECT_GT(moved, 0.1) << "the arm should have moved (test is not vacuous)";
  EXPECT_LE(drift / scale, 1e-8) << "drift " << drift << " J, scale " << scale << " J";
}

INSTANTIATE_TEST_SUITE_P(Models, ModelProperties, ::testing::ValuesIn(model_cases()),
                         [](const ::testing::TestParamInfo<ModelCase>& i) { return i.param.name; });

// ---------------------------------------------------------------------------------------
// PlanarChain(n = 2) is the same arm as Planar2. Both evaluate the same closed forms to
// round-off (different operation order): 1e-12 relative to each quantity's size.

void expect_close(const Matrix& a, const Matrix& b, const char* what, const Vector& q) {
  const double scale = std::max(1.0, max_abs(b));
  EXPECT_LE(max_abs(a - b), 1e-12 * scale) << what << " at q = " << q.transpose();
}

TEST(ChainVersusPlanar2, TwoLinkChainEqualsPlanar2) {
  for (const PlanarParams& p : {paper_leader(), paper_follower()}) {
    Planar2 p2(p);
    PlanarChain ch(p);
    ASSERT_EQ(ch.dof(), 2);
    std::mt19937 rng(9);
    Vector qdd2(2), qddc(2), t2(2), tc(2);
    for (int s = 0; s < kSamples; ++s) {
      const Vector q = random_vector(rng, 2, -kPi, kPi);
      const Vector qd = random_vector(rng, 2, -3.0, 3.0);
      const Vector tau = random_vector(rng, 2, -2.0, 2.0);
      const Vector3 f = Vector3(random_vector(rng, 3, -5.0, 5.0));
      expect_close(ch.mass_matrix(q), p2.mass_matrix(q), "M", q);
      expect_close(ch.coriolis_matrix(q, qd), p2.coriolis_matrix(q, qd), "C", q);
      expect_close(ch.gravity_at(q), p2.gravity_at(q), "G", q);
      expect_close(ch.jacobian(q), p2.jacobian(q), "J", q);
      expect_close(ch.forward_kinematics(q), p2.forward_kinematics(q), "FK", q);
      EXPECT_NEAR(ch.potential_energy(q), p2.potential_energy(q), 1e-12);
      p2.update(q, qd);
      ch.update(q, qd);
      expect_close(ch.ee_velocity(), p2.ee_velocity(), "ee_velocity", q);
      p2.jacobian_transpose_times(f, t2);
      ch.jacobian_transpose_times(f, tc);
      expect_close(tc, t2, "J^T f", q);
      p2.forward_dynamics(tau, qdd2);
      ch.forward_dynamics(tau, qddc);
      expect_close(qddc, qdd2, "qdd", q);
    }
  }
}

// The closed forms of docs/models.md §2 written out once more, at one state, so that a slip
// shared by both models (they were written by the same hand) is caught too.
TEST(Planar2ClosedForm, MatchesSpecFormulas) {
  const PlanarParams p = paper_follower();
  Planar2 arm(p);
  const double m1 = 0.23, m2 = 0.46, l1 = 0.3, l2 = 0.3, I1 = 0.03, I2 = 0.03, g = 9.81;
  const double a = I1 + I2 + (m1 + m2) * l1 * l1 + m2 * l2 * l2, b = m2 * l1 * l2,
               c = I2 + m2 * l2 * l2;
  Vector q(2), qd(2);
  q << 0.7, -1.1;
  qd << 0.9, -1.7;
  const double q1 = q[0], q2 = q[1];
  Matrix M(2, 2), C(2, 2);
  M << a + 2 * b * std::cos(q2), c + b * std::cos(q2), c + b * std::cos(q2), c;
  C << -qd[1], -(qd[0] + qd[1]), qd[0], 0.0;
  C *= b * std::sin(q2);
  Vector G(2);
  G << -(m1 + m2) * g * l1 * std::sin(q1) - m2 * g * l2 * std::sin(q1 + q2),
      -m2 * g * l2 * std::sin(q1 + q2);
  Vector3 x(l1 * std::sin(q1) + l2 * std::sin(q1 + q2), l1 * std::cos(q1) + l2 * std::cos(q1 + q2),
            0.0);
  Jacobian J(3, 2);
  J << l1 * std::cos(q1) + l2 * std::cos(q1 + q2), l2 * std::cos(q1 + q2),
      -l1 * std::sin(q1) - l2 * std::sin(q1 + q2), -l2 * std::sin(q1 + q2), 0.0, 0.0;
  expect_close(arm.mass_matrix(q), M, "M", q);
  expect_close(arm.coriolis_matrix(q, qd), C, "C", q);
  expect_close(arm.gravity_at(q), G, "G", q);
  expect_close(arm.forward_kinematics(q), x, "FK", q);
  expect_close(arm.jacobian(q), J, "J", q);
  Vector tau(2);
  tau << 0.3, -0.2;
  const Vector qdd_expected = M.inverse() * (tau - C * qd - G);
  expect_close(arm.forward_dynamics_at(q, qd, tau), qdd_expected, "qdd", q);
}

TEST(ModelConstruction, RejectsMismatchedParameters) {
  PlanarParams p = paper_leader();
  p.m = Vector::Constant(3, 0.1);
  EXPECT_THROW(Planar2{p}, teleop::InputError);
  EXPECT_THROW(PlanarChain{p}, teleop::InputError);  // l and I have length 2
  PlanarParams e;
  e.m.resize(0);
  e.l.resize(0);
  e.I.resize(0);
  EXPECT_THROW(PlanarChain{e}, teleop::InputError);
}

// ---------------------------------------------------------------------------------------
// The simulator's own code path: a config::Scenario from config/paper.json, endpoints from
// config::make_endpoint, and Endpoint::measure/control/integrate (5 RK4 sub-steps per
// 1 ms tick). The torques cannot all be zeroed (k_b > 0 is required), but with p_d
// (k_d = 0 by the table), B = 0, no operator torque (K_h = B_h = 0), no environment and a
// remote sample held fixed at q_rx, the controller applies τ = k_b (q_rx − q) + G(q): a
// conservative spring plus exact gravity compensation. So E = ½ q̇ᵀ M q̇ + ½ k_b ‖q − q_rx‖²
// is conserved. Measured drift over 10 s: ≤ 1e-10 of E(0) (ω = sqrt(k_b/M) ≈ 20 rad/s, RK4
// at 0.2 ms); tolerance 1e-9. Dropping the gravity compensation or a stage of RK4 fails.
TEST(SimulatorIntegrator, ConservativeSpringConservesEnergyThroughEndpoint) {
  using namespace teleop;
  const config::Scenario s = config::load_scenario(
      std::string(TELEOP_SOURCE_DIR) + "/config/paper.json",
      {"controller.B=0", "operator.K=0", "operator.B=0", R"(environment={"type":"none"})"});
  ASSERT_GT(s.controller.kb, 0.0);
  for (control::Role role : {control::Role::kLeader, control::Role::kFollower}) {
    const bool leader = role == control::Role::kLeader;
    auto ep = config::make_endpoint(s, role, "p_d");
    auto model = config::make_robot(leader ? s.leader.robot : s.follower.robot);
    sim::StateSample mine, remote;
    mine.resize(2);
    remote.resize(2);
    remote.q << 0.9, 0.3;    // spring anchor, away from q0
    remote.qd << 5.0, -5.0;  // multiplied by k_d = 0: must have no effect
    const double kb = s.controller.kb, h = s.control_period;
    auto energy = [&](const Vector& q, const Vector& qd) {
      return model->kinetic_energy(q, qd) + 0.5 * kb * (q - remote.q).squaredNorm();
    };
    const Vector q0 = ep->q();
    const double e0 = energy(ep->q(), ep->qd());
    ASSERT_GT(e0, 0.1);
    double drift = 0.0, moved = 0.0;
    const long K = std::lround(10.0 / h);
    for (long k = 0; k < K; ++k) {
      const double t = static_cast<double>(k) * h;
      ep->measure(k, t, mine);
      ep->control(remote, 0.0, 0.0);
      ep->integrate(t);
      drift = std::max(drift, std::fabs(energy(ep->q(), ep->qd()) - e0));
      moved = std::max(moved, (ep->q() - q0).cwiseAbs().maxCoeff());
    }
    EXPECT_GT(moved, 0.3) << control::role_name(role) << ": the arm should swing";
    EXPECT_LE(drift / e0, 1e-9) << control::role_name(role) << ": drift " << drift << " J of " << e0
                                << " J";
  }
}

// ---------------------------------------------------------------------------------------
// AngleTrig: sin/cos by the addition theorem from a libm base. The results are ≤ 1 in
// magnitude, so the error is absolute, in units of DBL_EPSILON (2 ulp of values in
// [0.5, 1)); 2 ε is "a few ulp" (measured: 1 ε; the addition theorem adds two products
// and a sum to libm's result). Relative ulp are meaningless near the zeros of sin/cos.

constexpr double kTrigTol = 2 * DBL_EPSILON;

struct TrigStats {
  double max_err = 0.0;
  long rebases = 0;  // steps that landed bitwise on libm (the re-base path)
};

void check_sequence(AngleTrig& t, double a, const std::vector<double>& steps, TrigStats& st) {
  for (double d : steps) {
    a += d;
    double s = 0.0, c = 0.0;
    t.eval(a, s, c);
    const double es = std::fabs(s - std::sin(a)), ec = std::fabs(c - std::cos(a));
    st.max_err = std::max({st.max_err, es, ec});
    if (s == std::sin(a) && c == std::cos(a)) ++st.rebases;
    ASSERT_LE(es, kTrigTol) << "a = " << a << ", step " << d;
    ASSERT_LE(ec, kTrigTol) << "a = " << a << ", step " << d;
  }
}

TEST(AngleTrig, SmallStepsMatchLibm) {
  std::mt19937 rng(10);
  // Steps of up to 0.3 kMaxStep: mostly the addition theorem, re-basing now and then.
  const double m = AngleTrig::kMaxStep;
  std::uniform_real_distribution<double> step(-0.3 * m, 0.3 * m);
  std::vector<double> steps(200000);
  for (double& d : steps) d = step(rng);
  for (double start : {0.0, 0.3, -2.0, 1e3, -5e4, 1e6}) {
    AngleTrig t;
    TrigStats st;
    check_sequence(t, start, steps, st);
    EXPECT_LE(st.max_err, kTrigTol) << "start " << start;
  }
}

TEST(AngleTrig, LargeStepsAndRebasingMatchLibm) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> big(1.001 * AngleTrig::kMaxStep, 3.0), sign(-1.0, 1.0);
  std::vector<double> steps(20000);
  for (double& d : steps) d = big(rng) * (sign(rng) < 0 ? -1.0 : 1.0);
  AngleTrig t;
  double a = 0.2;
  for (double d : steps) {
    a += d;
    double s = 0.0, c = 0.0;
    t.eval(a, s, c);
    // A step beyond kMaxStep from the base re-bases with libm: bitwise equal.
    ASSERT_EQ(s, std::sin(a)) << "a = " << a;
    ASSERT_EQ(c, std::cos(a)) << "a = " << a;
  }
}

TEST(AngleTrig, MixedStepsAndRk4StagePattern) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.0, 1.0), w(-40.0, 40.0);
  AngleTrig t;
  TrigStats st;
  std::vector<double> steps;
  // RK4 stage pattern of an angle turning at ω: a, a + ω dt/2 (twice), a + ω dt, with
  // occasional jumps (a new random state, as the model tests do).
  for (int k = 0; k < 50000; ++k) {
    if (u(rng) < 0.01) {
      steps.push_back(w(rng));
      continue;
    }
    const double om = w(rng) * 0.2e-3;
    steps.push_back(0.5 * om);
    steps.push_back(0.0);
    steps.push_back(0.5 * om);
    steps.push_back(-om);  // back to the sub-step start, then on
    steps.push_back(om);
  }
  check_sequence(t, 0.7, steps, st);
  EXPECT_GT(st.rebases, 100);  // the jumps did re-base
}

TEST(AngleTrig, StepBoundaryAndNaN) {
  AngleTrig t;
  double s = 0.0, c = 0.0;
  const double m = AngleTrig::kMaxStep;
  t.eval(1.0, s, c);  // re-base at 1.0 (|1 − 0| > kMaxStep)
  EXPECT_EQ(s, std::sin(1.0));
  // Steps up to kMaxStep from the base (the base stays 1.0: none of these re-bases).
  for (double d : {m, -m, 0.5 * m, -0.999 * m, 1e-9}) {
    t.eval(1.0 + d, s, c);
    EXPECT_LE(std::fabs(s - std::sin(1.0 + d)), kTrigTol) << d;
    EXPECT_LE(std::fabs(c - std::cos(1.0 + d)), kTrigTol) << d;
  }
  t.eval(1.0 + 1.001 * m, s, c);  // just beyond: re-base, bitwise libm
  EXPECT_EQ(s, std::sin(1.0 + 1.001 * m));
  EXPECT_EQ(c, std::cos(1.0 + 1.001 * m));
  t.eval(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s));
  EXPECT_TRUE(std::isnan(c));
  t.eval(0.25, s, c);  // recovers after NaN by re-basing
  EXPECT_EQ(s, std::sin(0.25));
  EXPECT_EQ(c, std::cos(0.25));
}

}  // namespace
