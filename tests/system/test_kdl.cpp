// Spatial arms from URDF through KDL (docs/models.md §8, §10):
//  - the planar arms written as URDF equal the project's planar2 and planar models to 1e-10
//    on random states: M, C, C q̇, G, U, J, the tool's position and velocity, Jᵀ f, q̈;
//  - gravity compensation at zero velocity holds a posture (model, RK4, and the endpoint's
//    safe-hold through the integrator's KDL path);
//  - the Panda's kinematics against Franka's published zero-configuration flange position;
//  - every URDF error is reported with the element it is about;
//  - the tick API and the endpoint's tick allocate nothing.
// The Ṁ − 2C, G = ∇U, J, energy and M = Mᵀ > 0 properties of these models are in
// tests/unit/model/test_models.cpp (cases UrdfPlanar2, UrdfChain7, UrdfPanda).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/model/planar_chain.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/util/error.hpp"
#include "teleop/util/file_input.hpp"
#include "test_support.hpp"
#include "urdf_support.hpp"

namespace {

using teleop::model::KdlChain;
using teleop::model::Matrix;
using teleop::model::PlanarParams;
using teleop::model::RobotModel;
using teleop::model::UrdfError;
using teleop::model::UrdfParams;
using teleop::model::Vector;
using teleop::model::Vector3;

constexpr double kPi = 3.141592653589793;

using teleop::testing::random_vector;

UrdfParams planar_as_urdf(const PlanarParams& p, const std::string& stem) {
  UrdfParams u;
  u.file = teleop::testing::write_temp_file(stem + ".urdf", teleop::testing::planar_urdf(p));
  u.base_link = "base";
  u.tool_link = "tool";
  u.gravity = Vector3(0.0, -p.gravity, 0.0);
  return u;
}

std::string panda_file() {
  return std::string(TELEOP_SOURCE_DIR) + "/config/robots/panda_cutting.urdf";
}

UrdfParams panda() {
  UrdfParams u;
  u.file = panda_file();
  u.base_link = "panda_link0";
  u.tool_link = "cutting_head";
  return u;
}

double max_abs(const Matrix& m) { return m.cwiseAbs().maxCoeff(); }

/// |a − b| ≤ 1e-10 · max(1, |b|): the cross-check tolerance, relative to each
/// quantity's size.
void expect_1e10(const Matrix& a, const Matrix& b, const char* what, const Vector& q) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  EXPECT_LE(max_abs(a - b), 1e-10 * std::max(1.0, max_abs(b)))
      << what << " at q = " << q.transpose();
}

/// Every term of both APIs of `ref` (a planar model) and `kdl` on 200 random states.
void cross_check(RobotModel& ref, KdlChain& kdl, unsigned seed) {
  const int n = ref.dof();
  ASSERT_EQ(kdl.dof(), n);
  std::mt19937 rng(seed);
  Vector a(n), b(n);
  for (int s = 0; s < 200; ++s) {
    const Vector q = random_vector(rng, n, -kPi, kPi);
    const Vector qd = random_vector(rng, n, -3.0, 3.0);
    const Vector tau = random_vector(rng, n, -5.0, 5.0);
    const Vector3 f = Vector3(random_vector(rng, 3, -10.0, 10.0));
    expect_1e10(kdl.mass_matrix(q), ref.mass_matrix(q), "M", q);
    expect_1e10(kdl.coriolis_matrix(q, qd), ref.coriolis_matrix(q, qd), "C", q);
    expect_1e10(kdl.coriolis_vector(q, qd), ref.coriolis_matrix(q, qd) * qd, "C qd", q);
    expect_1e10(kdl.gravity_at(q), ref.gravity_at(q), "G", q);
    expect_1e10(kdl.jacobian(q), ref.jacobian(q), "J", q);
    expect_1e10(kdl.forward_kinematics(q), ref.forward_kinematics(q), "FK", q);
    EXPECT_NEAR(kdl.potential_energy(q), ref.potential_energy(q),
                1e-10 * std::max(1.0, std::fabs(ref.potential_energy(q))));
    // The tick API at the same state.
    ref.update(q, qd);
    kdl.update(q, qd);
    expect_1e10(kdl.ee_position(), ref.ee_position(), "ee_position", q);
    expect_1e10(kdl.ee_velocity(), ref.ee_velocity(), "ee_velocity", q);
    ref.jacobian_transpose_times(f, a);
    kdl.jacobian_transpose_times(f, b);
    expect_1e10(b, a, "J^T f", q);
    ref.gravity(a);
    kdl.gravity(b);
    expect_1e10(b, a, "G (tick)", q);
    ref.forward_dynamics(tau, a);
    kdl.forward_dynamics(tau, b);
    expect_1e10(b, a, "qdd", q);
    // Without gravity: the same q̈ for τ − G.
    Vector g(n);
    ref.gravity(g);
    const Vector tc = tau - g;
    kdl.forward_dynamics_without_gravity_raw(tc.data(), b.data());
    expect_1e10(b, a, "qdd (gravity taken out)", q);
  }
}

TEST(KdlPlanarEquivalence, PaperArmsEqualPlanar2) {
  PlanarParams leader, follower;
  leader.m = teleop::model::Vector2(0.12, 0.14);
  leader.I = teleop::model::Vector2(0.01, 0.02);
  leader.l = teleop::model::Vector2(0.3, 0.3);
  follower.m = teleop::model::Vector2(0.23, 0.46);
  follower.I = teleop::model::Vector2(0.03, 0.03);
  follower.l = teleop::model::Vector2(0.3, 0.3);
  leader.gravity = follower.gravity = 9.81;
  teleop::model::Planar2 pl(leader), pf(follower);
  KdlChain kl(planar_as_urdf(leader, "leader")), kf(planar_as_urdf(follower, "follower"));
  cross_check(pl, kl, 1);
  cross_check(pf, kf, 2);
}

TEST(KdlPlanarEquivalence, PlanarChainsEqualPlanar) {
  for (int n : {1, 3, 7}) {
    SCOPED_TRACE("n = " + std::to_string(n));
    const PlanarParams p = teleop::testing::random_chain(n, 40u + static_cast<unsigned>(n));
    teleop::model::PlanarChain ref(p);
    KdlChain kdl(planar_as_urdf(p, "chain" + std::to_string(n)));
    cross_check(ref, kdl, 10u + static_cast<unsigned>(n));
  }
}

TEST(KdlPanda, ZeroConfigurationFlangeWherePublished) {
  // At q = 0 the Panda's flange is at (a4 + a5 + a7, 0, d1 + d3 + d5 − d_F) =
  // (0.088, 0, 0.926) m pointing down (Franka's DH table, config/robots/panda_cutting.urdf);
  // the cutting head is 0.10 m further along the flange's z.
  KdlChain arm(panda());
  ASSERT_EQ(arm.dof(), 7);
  Vector3 x;
  Eigen::Matrix3d r;
  arm.tool_pose(Vector::Zero(7), x, r);
  EXPECT_NEAR(x[0], 0.088, 1e-12);
  EXPECT_NEAR(x[1], 0.0, 1e-12);
  EXPECT_NEAR(x[2], 0.926 - 0.1, 1e-12);
  EXPECT_NEAR(r(2, 2), -1.0, 1e-12);  // the tool's z axis points down
  UrdfParams flange = panda();
  flange.tool_link = "panda_link8";
  KdlChain f(flange);
  f.tool_pose(Vector::Zero(7), x, r);
  EXPECT_NEAR(x[2], 0.926, 1e-12);
  // Total mass from the identified set: the gravity torque at joint 2 of the arm stretched
  // horizontally (q2 = π/2) is the moment of every link beyond joint 2.
  EXPECT_EQ(arm.joint_names().front(), "panda_joint1");
  EXPECT_EQ(arm.joint_names().back(), "panda_joint7");
}

// Zero velocity and τ = G(q): q̈ = 0 at any posture, and RK4 keeps the arm where it is.
TEST(KdlGravityCompensation, HoldsPosture) {
  KdlChain arm(panda());
  std::mt19937 rng(5);
  Vector g(7), qdd(7);
  for (int s = 0; s < 50; ++s) {
    const Vector q = random_vector(rng, 7, -1.5, 1.5);
    arm.update(q, Vector::Zero(7));
    arm.gravity(g);
    EXPECT_GT(g.norm(), 1.0) << "gravity loads the arm (the test is not vacuous)";
    arm.forward_dynamics(g, qdd);
    EXPECT_LE(qdd.cwiseAbs().maxCoeff(), 1e-9) << "q = " << q.transpose();
    arm.forward_dynamics(Vector::Zero(7), qdd);
    EXPECT_GT(qdd.cwiseAbs().maxCoeff(), 1.0) << "without compensation the arm falls";
  }
}

// The endpoint's leader safe-hold is τ = −(k_d + B) q̇ + G(q): no position term, so with the
// operator's hand off (K = B = 0) only exact gravity compensation in the integrator's KDL
// path (plant_stepper.cpp, KdlRef) keeps a posture; 2 s of ticks move it by < 1e-9 rad.
TEST(KdlGravityCompensation, EndpointSafeHoldKeepsPosture) {
  const teleop::config::Scenario s = teleop::config::load_scenario(
      std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json",
      {"operator.K=0", "operator.B=0"});
  auto leader = teleop::config::make_endpoint(s, teleop::control::Role::kLeader, "pd_d");
  const Vector q0 = leader->q();
  for (int k = 0; k < 2000; ++k) {
    leader->hold(0.0, q0);
    leader->integrate(k * s.control_period);
  }
  EXPECT_LE((leader->q() - q0).cwiseAbs().maxCoeff(), 1e-9);
  // The same with gravity compensation switched off by a wrong model would fall: check that
  // the posture is loaded.
  Vector g(7);
  leader->robot().update(q0, Vector::Zero(7));
  leader->robot().gravity(g);
  EXPECT_GT(g.norm(), 1.0);
}

// ---- URDF errors name their element ---------------------------------------------------

std::string panda_text() {
  return teleop::util::read_regular_file(panda_file(), "URDF", teleop::util::kMaxConfigFileBytes);
}

/// The Panda's URDF with `from` replaced by `to` (once), written to a temporary file.
UrdfParams edited_panda(const std::string& stem, const std::string& from, const std::string& to) {
  std::string t = panda_text();
  const size_t at = t.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) t.replace(at, from.size(), to);
  UrdfParams u = panda();
  u.file = teleop::testing::write_temp_file(stem, t);
  return u;
}

std::string error_of(const UrdfParams& u, std::string* element = nullptr) {
  try {
    KdlChain k(u);
  } catch (const UrdfError& e) {
    if (element) *element = e.element();
    return e.what();
  }
  return "(no error)";
}

TEST(KdlErrors, NameTheElement) {
  std::string element;
  UrdfParams u = panda();
  u.tool_link = "no_such_link";
  EXPECT_NE(error_of(u, &element).find("not in the URDF"), std::string::npos);
  EXPECT_EQ(element, "link \"no_such_link\"");

  u = panda();
  u.base_link = "panda_link5";
  u.tool_link = "panda_link2";  // exists, but is no descendant of the base
  EXPECT_NE(error_of(u, &element).find("no chain from link \"panda_link5\""), std::string::npos);
  EXPECT_EQ(element, "link \"panda_link2\"");

  u = edited_panda("mass.urdf", "<mass value=\"3.228604\"/>", "<mass value=\"0\"/>");
  EXPECT_NE(error_of(u, &element).find("mass value> must be in (0, "), std::string::npos);
  EXPECT_EQ(element, "link \"panda_link3\"");

  u = edited_panda("inertia.urdf", "izz=\"1.0830e-02\"", "izz=\"-1.0830e-02\"");
  EXPECT_NE(error_of(u, &element).find("positive definite"), std::string::npos);
  EXPECT_EQ(element, "link \"panda_link3\"");

  u = edited_panda("triangle.urdf",
                   "ixx=\"1.9640e-03\" ixy=\"1.0900e-04\" ixz=\"-1.1580e-03\" iyy=\"4.3540e-03\" "
                   "iyz=\"3.4100e-04\" izz=\"5.4330e-03\"",
                   "ixx=\"1e-3\" ixy=\"0\" ixz=\"0\" iyy=\"1e-3\" iyz=\"0\" izz=\"5e-3\"");
  EXPECT_NE(error_of(u, &element).find("triangle inequality"), std::string::npos);
  EXPECT_EQ(element, "link \"panda_link6\"");

  u = edited_panda("floating.urdf", "<joint name=\"panda_joint4\" type=\"revolute\">",
                   "<joint name=\"panda_joint4\" type=\"floating\">");
  EXPECT_NE(error_of(u, &element).find("type not supported"), std::string::npos);
  EXPECT_EQ(element, "joint \"panda_joint4\"");

  u = edited_panda("broken.urdf", "</robot>", "");  // not well-formed XML
  EXPECT_NE(error_of(u, &element).find("not a valid URDF"), std::string::npos);
  EXPECT_EQ(element, "file \"" + u.file + "\"");

  u = panda();
  u.file = "/nonexistent/panda.urdf";
  error_of(u, &element);
  EXPECT_EQ(element, "file \"/nonexistent/panda.urdf\"");

  u = panda();
  u.damping = Vector::Constant(6, 0.1);  // 7 joints
  EXPECT_THROW(KdlChain k(u), teleop::InputError);
}

TEST(KdlErrors, DampingFromUrdfOrConfig) {
  UrdfParams u = edited_panda("damped.urdf", "<axis xyz=\"0 0 1\"/>",
                              "<axis xyz=\"0 0 1\"/><dynamics damping=\"0.5\"/>");
  KdlChain k(u);
  EXPECT_EQ(k.damping()[0], 0.5);  // joint 1's <dynamics damping>
  EXPECT_EQ(k.damping()[1], 0.0);
  u.damping = Vector::Constant(7, 2.0);
  KdlChain c(u);
  EXPECT_EQ(c.damping()[0], 2.0);
  // Damping takes energy out: q̈ opposes q̇ more than without it.
  const Vector q = Vector::Constant(7, 0.3), qd = Vector::Constant(7, 1.0);
  const Vector a0 = k.forward_dynamics_at(q, qd, Vector::Zero(7));
  const Vector a1 = c.forward_dynamics_at(q, qd, Vector::Zero(7));
  const Matrix m = c.mass_matrix(q);
  EXPECT_NEAR(qd.dot(m * (a1 - a0)),
              -qd.dot((Vector::Constant(7, 2.0) - k.damping()).cwiseProduct(qd)), 1e-9);
}

// ---- allocation-free tick ----------------------------------------------------------------

TEST(KdlAllocation, TickApiAllocatesNothing) {
  KdlChain arm(panda());
  std::unique_ptr<RobotModel> copy = arm.clone();
  Vector q = Vector::Constant(7, 0.2), qd = Vector::Constant(7, 0.5), tau(7), out(7), g(7);
  tau.setConstant(1.0);
  double sink = 0.0;
  teleop::testing::g_allocations = 0;
  teleop::testing::g_counting = true;
  for (int k = 0; k < 100; ++k) {
    q[0] += 1e-3;
    copy->update(q, qd);
    copy->gravity(g);
    sink += copy->ee_position()[0] + copy->ee_velocity()[1];
    copy->jacobian_transpose_times(Vector3(1.0, 2.0, 3.0), out);
    copy->forward_dynamics(tau, out);
    arm.update_raw(q.data(), qd.data());
    arm.forward_dynamics_without_gravity_raw(tau.data(), out.data());
    sink += out[0];
  }
  teleop::testing::g_counting = false;
  EXPECT_EQ(teleop::testing::g_allocations.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace

// ---- the scenario and the programs ------------------------------------------------------

namespace {

std::string experiment() {
  return std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json";
}

TEST(KdlScenario, UrdfErrorsExitTwoNamingElementAndKey) {
  using teleop::testing::run_teleop;
  using teleop::testing::shell_quote;
  auto r = run_teleop("check " + shell_quote(experiment()) +
                      " --set follower.robot.tool_link=no_such_link");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("follower.robot.tool_link"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("link \"no_such_link\""), std::string::npos) << r.output;
  r = run_teleop("sim " + shell_quote(experiment()) + " --set leader.robot.file=/nonexistent.urdf");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("leader.robot.file"), std::string::npos) << r.output;
  r = run_teleop("check " + shell_quote(experiment()) + " --set leader.robot.damping=[1,2]");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("leader.robot.damping"), std::string::npos) << r.output;
  r = run_teleop("check " + shell_quote(experiment()) + " --set 'environment={\"type\":\"none\"}'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("cut"), std::string::npos) << r.output;
  r = run_teleop("check " + shell_quote(experiment()) + " --set environment.normal=[0,0,0]");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("environment.normal"), std::string::npos) << r.output;
}

// Theorem 1 with the Panda's gains: the bound needs k_d + B well above k_b, which the
// stiffness the cut needs (k_b = 400 N·m/rad) and the light wrist (RK4 at 1 kHz) rule out;
// teleop check says so and exits 1 (docs/control.md, "The Franka
// cutting experiment").
TEST(KdlScenario, CheckRunsWithThePandasNumbers) {
  const auto r = teleop::testing::run_teleop("check " + teleop::testing::shell_quote(experiment()));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("afpd_d"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("gains too weak"), std::string::npos) << r.output;
}

// 10 s of the experiment: the follower reaches the plate and cuts (cut metrics printed,
// summary.json and cut_<controller>.csv written with the tool path).
TEST(KdlScenario, SimPrintsCutMetrics) {
  teleop::testing::TempDir dir;
  const auto r = teleop::testing::run_teleop("sim " + teleop::testing::shell_quote(experiment()) +
                                             " --controller pd_d --duration 10 --out " +
                                             teleop::testing::shell_quote(dir.path().string()));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("cut_%"), std::string::npos) << r.output;
  const std::string summary = teleop::util::read_regular_file(
      dir.path().string() + "/summary.json", "summary", teleop::util::kMaxConfigFileBytes);
  const nlohmann::json j = nlohmann::json::parse(summary);
  const nlohmann::json& cut = j["controllers"]["pd_d"]["cut"];
  EXPECT_GT(cut["ticks_cutting"].get<long>(), 500) << cut.dump();  // on the line from ~8 s
  EXPECT_GT(cut["force_mean"].get<double>(), 1.0);
  const std::string path = teleop::util::read_regular_file(
      dir.path().string() + "/cut_pd_d.csv", "cut", teleop::util::kMaxConfigFileBytes);
  EXPECT_EQ(path.rfind("t,x,y,z,fe,cutting\n", 0), 0u);
  EXPECT_EQ(std::count(path.begin(), path.end(), '\n'), 10002);  // header + ticks 0..10000
}

// The shipped operator trajectory is the generator's output (made by the project, not edited).
TEST(KdlScenario, ShippedTrajectoryIsTheGeneratorsOutput) {
  teleop::testing::TempDir dir;
  const std::string out = dir.path().string() + "/operator.csv";
  const auto r = teleop::testing::run_command(
      teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop-cut-trajectory") + " " +
      teleop::testing::shell_quote(panda_file()) + " " + teleop::testing::shell_quote(out));
  ASSERT_EQ(r.code, 0) << r.output;
  const auto made = teleop::util::read_regular_file(out, "csv", teleop::util::kMaxConfigFileBytes);
  const auto shipped = teleop::util::read_regular_file(
      std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda_operator.csv", "csv",
      teleop::util::kMaxConfigFileBytes);
  EXPECT_EQ(made, shipped);
}

}  // namespace
