// The actuators' bounds (docs/models.md §7): every joint torque an endpoint applies is
// clipped at its limit (the Panda's published per-joint limits from the URDF, a configurable
// one for the planar arms), the leader's rendered force at its device's limit, and each tick
// in which a limit acted is counted.
//
// - An absurd force (1e5 N) fed to the leader's controller: the leader's torque stays within
//   its limits, its rendered force at max_force, and the arm's speed is what that torque can
//   give (on the code before the limits: |τ| ~ 1e4 N·m and hundreds of rad/s).
// - A follower far from the leader: its torque at the Panda's 87 / 12 N·m.
// - Clipping inside the integrator: the two-lane planar2 kernel against the generic stepper
//   (the `planar` chain), and the KDL stepper's lazy gravity against a plain clip through the
//   virtual model API, agree to round-off while the limits act.
// - The paper scenario reaches no limit (the golden results do not change).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/sim/simulation.hpp"
#include "test_support.hpp"

namespace {

using namespace teleop;
using control::Role;
using Eigen::VectorXd;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";
const std::string kPanda = std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json";
const std::string kPandaUrdf = std::string(TELEOP_SOURCE_DIR) + "/config/robots/panda_cutting.urdf";

// Franka Emika's datasheet: joints 1–4 87 N·m, joints 5–7 12 N·m.
VectorXd franka_limits() {
  VectorXd l(7);
  l << 87, 87, 87, 87, 12, 12, 12;
  return l;
}

model::UrdfParams panda_params() {
  model::UrdfParams p;
  p.file = kPandaUrdf;
  p.base_link = "panda_link0";
  p.tool_link = "cutting_head";
  return p;
}

/// The remote side's sample at rest at q, carrying `force`.
sim::StateSample at_rest(const VectorXd& q, double force) {
  sim::StateSample s;
  s.resize(static_cast<int>(q.size()));
  s.q = q;
  s.force = force;
  return s;
}

struct Peak {
  double tau_over = -1e300;  // max over ticks and joints of |τ_i| − limit_i
  double speed = 0.0;        // max |q̇_i|
  double rendered = 0.0;     // max |rendered force|
};

/// `ticks` ticks of one endpoint against a fixed remote sample.
Peak drive(sim::Endpoint& ep, const sim::StateSample& remote, long ticks, double h,
           const VectorXd& limit) {
  Peak p;
  sim::StateSample own;
  own.resize(ep.dof());
  for (long k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * h;
    ep.measure(k, t, own);
    ep.control(remote, 0.0, 0.0);
    p.tau_over = std::max(p.tau_over, (ep.tau().cwiseAbs() - limit).maxCoeff());
    p.rendered = std::max(p.rendered, std::fabs(ep.rendered_force()));
    ep.integrate(t);
    p.speed = std::max(p.speed, ep.qd().cwiseAbs().maxCoeff());
  }
  return p;
}

struct Case {
  const char* name;
  std::string config;
  VectorXd limit;  // the joints' limits the scenario has by default (N·m)
  double speed;    // rad/s the arm stays below with its rendered force within 100 N
  // rad/s it stays below with its torque within `limit`: a motor at its limit no longer
  // damps, the operator's B_h does (planar2: about 50 N·m / 2 N·m·s/rad).
  double saturated_speed;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class HugeForceAtLeader : public ::testing::TestWithParam<Case> {};

// The case: one follower sample with a finite contact force of 1e5 N. The device
// renders its 100 N (the default max_force) at most.
TEST_P(HugeForceAtLeader, RenderedForceAndTorqueStayWithinLimits) {
  const Case& c = GetParam();
  const config::Scenario s = config::load_scenario(c.config);
  auto leader = config::make_endpoint(s, Role::kLeader, "pd_d_e");
  const Peak p = drive(*leader, at_rest(s.follower.q0, 1e5), 200, s.control_period, c.limit);
  EXPECT_LE(p.tau_over, 0.0) << "a joint torque beyond its limit";
  EXPECT_LE(p.rendered, 100.0) << "the rendered force beyond the default max_force (100 N)";
  EXPECT_GE(p.rendered, 100.0) << "the device should render its full force";
  EXPECT_LT(p.speed, c.speed) << "rad/s";
  std::printf("%s: max |tau| - limit %.3g N·m, max |qd| %.3g rad/s\n", c.name, p.tau_over, p.speed);
}

// The same with a device that renders any force: the joints' limits alone bound the torque.
TEST_P(HugeForceAtLeader, TorqueStaysWithinLimitsWithoutForceLimit) {
  const Case& c = GetParam();
  const config::Scenario s = config::load_scenario(c.config, {"leader.robot.max_force=1e6"});
  auto leader = config::make_endpoint(s, Role::kLeader, "pd_d_e");
  const Peak p = drive(*leader, at_rest(s.follower.q0, 1e5), 200, s.control_period, c.limit);
  EXPECT_LE(p.tau_over, 0.0) << "a joint torque beyond its limit";
  EXPECT_GE(p.tau_over, -1e-12) << "a joint should be at its limit";
  EXPECT_LT(p.speed, c.saturated_speed) << "rad/s";
  std::printf("%s, no force limit: max |qd| %.3g rad/s\n", c.name, p.speed);
}

INSTANTIATE_TEST_SUITE_P(
    Arms, HugeForceAtLeader,
    ::testing::Values(Case{"planar2", kPaper, VectorXd::Constant(2, 50.0), 2.0, 40.0},
                      Case{"panda", kPanda, franka_limits(), 2.0, 10.0}),
    [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

TEST(ActuatorLimits, LeaderCountsForceAndTorqueTicks) {
  const config::Scenario s = config::load_scenario(kPaper);
  auto leader = config::make_endpoint(s, Role::kLeader, "pd_d_e");
  EXPECT_EQ(leader->limits().force, 100.0);
  drive(*leader, at_rest(s.follower.q0, 1e5), 50, s.control_period, leader->limits().torque);
  EXPECT_EQ(leader->saturation().force_ticks, 50);
  EXPECT_EQ(leader->saturation().torque_ticks, 0);     // J_lᵀ 100 N is below 50 N·m here
  EXPECT_DOUBLE_EQ(leader->rendered_force(), -100.0);  // F_h* = −α F̂, α = 1
  auto strong = config::make_endpoint(config::load_scenario(kPaper, {"leader.robot.max_force=1e6"}),
                                      Role::kLeader, "pd_d_e");
  drive(*strong, at_rest(s.follower.q0, 1e5), 50, s.control_period, strong->limits().torque);
  EXPECT_EQ(strong->saturation().force_ticks, 0);
  EXPECT_EQ(strong->saturation().torque_ticks, 50);
  // A small force is rendered as it is, and counts nothing more.
  auto calm = config::make_endpoint(s, Role::kLeader, "pd_d_e");
  const Peak p =
      drive(*calm, at_rest(s.leader.q0, 0.5), 50, s.control_period, calm->limits().torque);
  EXPECT_DOUBLE_EQ(calm->rendered_force(), -0.5);
  EXPECT_EQ(calm->saturation().force_ticks, 0);
  EXPECT_EQ(calm->saturation().torque_ticks, 0);
  EXPECT_LT(p.tau_over, -40.0);
}

TEST(ActuatorLimits, PandaUrdfCarriesFrankasJointLimits) {
  const model::KdlChain panda(panda_params());
  EXPECT_EQ(panda.effort_limits(), franka_limits());
  const config::Scenario s = config::load_scenario(kPanda);
  EXPECT_EQ(s.leader.robot.limits.torque, franka_limits());
  EXPECT_EQ(s.follower.robot.limits.torque, franka_limits());
  EXPECT_EQ(s.leader.robot.limits.force, 100.0);
  // robot.max_torque tightens the URDF's limits, never loosens them.
  const config::Scenario t =
      config::load_scenario(kPanda, {"follower.robot.max_torque=[50,100,50,50,5,50,5]"});
  VectorXd want(7);
  want << 50, 87, 50, 50, 5, 12, 5;
  EXPECT_EQ(t.follower.robot.limits.torque, want);
}

// The bound the KDL stepper uses to skip G(q) when no joint can reach its limit.
TEST(ActuatorLimits, PandaGravityBoundHoldsEverywhere) {
  model::KdlChain panda(panda_params());
  const VectorXd bound = panda.gravity_bound();
  ASSERT_EQ(bound.size(), 7);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.2, 3.2);
  VectorXd q(7), g(7), worst = VectorXd::Zero(7);
  for (int trial = 0; trial < 5000; ++trial) {
    for (int i = 0; i < 7; ++i) q[i] = angle(rng);
    panda.update(q, VectorXd::Zero(7));
    panda.gravity(g);
    worst = worst.cwiseMax(g.cwiseAbs());
  }
  for (int i = 0; i < 7; ++i) {
    EXPECT_TRUE(std::isfinite(bound[i])) << "joint " << i + 1;
    EXPECT_LE(worst[i], bound[i]) << "joint " << i + 1;
  }
  EXPECT_GT(worst[1], 10.0) << "the shoulder carries the arm";
  std::printf("max |G| sampled vs bound (N·m):");
  for (int i = 0; i < 7; ++i) std::printf(" %.2f/%.2f", worst[i], bound[i]);
  std::printf("\n");
}

// A follower 0.5 rad from the leader on every joint: k_b · 0.5 = 200 N·m asked of each joint.
TEST(ActuatorLimits, PandaFollowerTorqueClippedAtFrankasLimits) {
  const config::Scenario s = config::load_scenario(kPanda);
  auto follower = config::make_endpoint(s, Role::kFollower, "pd_d");
  const VectorXd target = s.leader.q0.array() + 0.5;
  sim::StateSample own;
  own.resize(7);
  follower->measure(0, 0.0, own);
  follower->control(at_rest(target, 0.0), 0.0, 0.0);
  EXPECT_EQ(follower->tau().cwiseAbs(), franka_limits()) << follower->tau().transpose();
  follower->integrate(0.0);
  const Peak p = drive(*follower, at_rest(target, 0.0), 100, s.control_period, franka_limits());
  EXPECT_LE(p.tau_over, 0.0);
  EXPECT_EQ(follower->saturation().torque_ticks, 101);
  EXPECT_EQ(follower->saturation().force_ticks, 0);
}

/// A RobotModel that forwards to another: make_plant_stepper then takes its generic path
/// through the virtual API (VirtualModel), which clips the full torque with G evaluated.
template <class M>
class Forwarding final : public model::RobotModel {
 public:
  explicit Forwarding(std::unique_ptr<model::RobotModel> m) : m_(std::move(m)) {}
  int dof() const noexcept override { return m_->dof(); }
  std::string name() const override { return m_->name(); }
  std::unique_ptr<model::RobotModel> clone() const override {
    return std::make_unique<Forwarding>(m_->clone());
  }
  void update(const VectorXd& q, const VectorXd& qd) noexcept override { m_->update(q, qd); }
  void gravity(VectorXd& g) const noexcept override { m_->gravity(g); }
  model::Vector3 ee_position() const noexcept override { return m_->ee_position(); }
  model::Vector3 ee_velocity() const noexcept override { return m_->ee_velocity(); }
  void jacobian_transpose_times(const model::Vector3& f, VectorXd& tau) const noexcept override {
    m_->jacobian_transpose_times(f, tau);
  }
  void forward_dynamics(const VectorXd& tau, VectorXd& qdd) noexcept override {
    m_->forward_dynamics(tau, qdd);
  }
  model::Matrix mass_matrix(const VectorXd& q) const override { return m_->mass_matrix(q); }
  model::Matrix coriolis_matrix(const VectorXd& q, const VectorXd& qd) const override {
    return m_->coriolis_matrix(q, qd);
  }
  double potential_energy(const VectorXd& q) const override { return m_->potential_energy(q); }

 private:
  std::unique_ptr<model::RobotModel> m_;
};

/// The scenario's follower endpoint, its robot wrapped in Forwarding when `generic`.
std::unique_ptr<sim::Endpoint> follower_endpoint(const config::Scenario& s, bool generic) {
  sim::PlantParts parts;
  parts.robot = config::make_robot(s.follower.robot);
  if (generic) parts.robot = std::make_unique<Forwarding<model::KdlChain>>(std::move(parts.robot));
  parts.environment = std::make_unique<env::Plane>(s.environment.plane);
  parts.sensor = std::make_unique<env::ForceSensor>(s.force_sensor);
  parts.limits = s.follower.robot.limits;
  auto ctrl = config::make_controller_maker(s, "pd_d")(Role::kFollower, s.dof());
  return std::make_unique<sim::Endpoint>(Role::kFollower, std::move(parts), std::move(ctrl),
                                         s.follower.q0, s.control_period, s.physics_substeps);
}

// KdlRef clips clip(τ_c + G) − G with G only when a joint is near its limit; the virtual path
// evaluates G at every stage and clips τ itself. The same numbers while limits act (joints 1,
// 5–7 asked for more than they have, the others not), to round-off.
TEST(ActuatorLimits, KdlLazyGravityClipEqualsPlainClip) {
  const config::Scenario s = config::load_scenario(kPanda, {"physics_substeps=2"});
  auto lazy = follower_endpoint(s, false);
  auto plain = follower_endpoint(s, true);
  VectorXd target = s.leader.q0;
  target[0] += 1.5;               // 600 N·m asked of joint 1
  target[3] += 0.1;               // 40 N·m of joint 4: within its 87
  target.tail(3).array() += 0.3;  // 120 N·m of joints 5–7
  const sim::StateSample remote = at_rest(target, 0.0);
  drive(*lazy, remote, 300, s.control_period, franka_limits());
  drive(*plain, remote, 300, s.control_period, franka_limits());
  EXPECT_GT(lazy->saturation().torque_ticks, 10);
  EXPECT_EQ(lazy->saturation().torque_ticks, plain->saturation().torque_ticks);
  EXPECT_LE((lazy->q() - plain->q()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((lazy->qd() - plain->qd()).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_GT((lazy->q() - s.follower.q0).cwiseAbs().maxCoeff(), 0.05) << "the arm should move";
}

config::Scenario paper(std::vector<std::string> sets) {
  return config::load_scenario(kPaper, std::move(sets));
}

// The two-lane planar2 kernel and the generic stepper (the `planar` chain) under limits that
// act most of the run: the same trajectories (test_integrator.cpp's tolerance) and counts.
TEST(ActuatorLimits, Planar2KernelClipsLikeGenericStepper) {
  std::vector<std::string> sets = {"duration=5", "leader.robot.max_torque=[1.5,2.5]",
                                   "follower.robot.max_torque=0.8"};
  const config::Scenario fast = paper(sets);
  sets.push_back("leader.robot.model=planar");
  sets.push_back("follower.robot.model=planar");
  const config::Scenario generic = paper(sets);
  const sim::SimulationResult a = config::make_simulation(fast, "afpd_d").run(true);
  const sim::SimulationResult b = config::make_simulation(generic, "afpd_d").run(true);
  ASSERT_TRUE(a.log && b.log);
  ASSERT_EQ(a.log->rows(), b.log->rows());
  const sim::Columns& c = a.log->columns();
  double max_dq = 0.0, max_tau_l = 0.0, max_tau_f = 0.0;
  for (size_t k = 0; k < a.log->rows(); ++k) {
    const double* ra = a.log->row(k);
    const double* rb = b.log->row(k);
    for (int i = 0; i < 2; ++i) {
      for (int col : {c.ql + i, c.qf + i, c.dql + i, c.dqf + i})
        max_dq = std::max(max_dq, std::fabs(ra[col] - rb[col]));
      max_tau_l = std::max(max_tau_l, std::fabs(ra[c.taul + i]) - (i == 0 ? 1.5 : 2.5));
      max_tau_f = std::max(max_tau_f, std::fabs(ra[c.tauf + i]) - 0.8);
    }
  }
  EXPECT_LE(max_dq, 1e-9);
  EXPECT_LE(max_tau_l, 0.0);
  EXPECT_LE(max_tau_f, 0.0);
  EXPECT_GT(a.saturation.leader.torque_ticks, 100);
  EXPECT_GT(a.saturation.follower.torque_ticks, 100);
  EXPECT_EQ(a.saturation.leader.torque_ticks, b.saturation.leader.torque_ticks);
  EXPECT_EQ(a.saturation.follower.torque_ticks, b.saturation.follower.torque_ticks);
  EXPECT_EQ(a.saturation.leader.force_ticks, 0);
}

// The defaults are above everything the paper scenario asks (its golden results hold).
TEST(ActuatorLimits, PaperScenarioReachesNoLimit) {
  const config::Scenario s = paper({});
  EXPECT_EQ(s.leader.robot.limits.torque, VectorXd::Constant(2, 50.0));
  for (const char* type : {"p_d", "pd_d", "pd_d_gamma", "pd_d_e", "afpd_d"}) {
    const sim::SimulationResult r = config::make_simulation(s, type).run(false);
    EXPECT_EQ(r.saturation.leader.torque_ticks, 0) << type;
    EXPECT_EQ(r.saturation.leader.force_ticks, 0) << type;
    EXPECT_EQ(r.saturation.follower.torque_ticks, 0) << type;
  }
}

TEST(ActuatorLimits, ConfigKeysAndErrors) {
  EXPECT_EQ(paper({"leader.robot.max_torque=7"}).leader.robot.limits.torque,
            VectorXd::Constant(2, 7.0));
  EXPECT_EQ(paper({"leader.robot.max_force=3.5"}).leader.robot.limits.force, 3.5);
  auto error = [](std::vector<std::string> sets) {
    try {
      paper(std::move(sets));
    } catch (const config::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error({"leader.robot.max_torque=0"}).find("leader.robot.max_torque"),
            std::string::npos);
  EXPECT_NE(error({"leader.robot.max_torque=[1,2,3]"}).find("leader.robot.max_torque"),
            std::string::npos);
  EXPECT_NE(error({"leader.robot.max_force=-1"}).find("leader.robot.max_force"), std::string::npos);
  // The follower renders no force: the key is not one of its robot's.
  EXPECT_NE(error({"follower.robot.max_force=10"}).find("follower.robot"), std::string::npos);
}

// `teleop sim` counts the saturated ticks of each side in summary.json.
TEST(ActuatorLimits, SimSummaryCountsSaturatedTicks) {
  teleop::testing::TempDir dir;
  const teleop::testing::CommandResult r = teleop::testing::run_teleop(
      "sim " + teleop::testing::shell_quote(kPaper) +
      " --controller pd_d_e --duration 2 --quiet --set leader.robot.max_torque=1.5 "
      "--set leader.robot.max_force=0.01 --out " +
      teleop::testing::shell_quote(dir.path().string()));
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir.path() / "summary.json");
  const auto j = nlohmann::json::parse(in);
  const auto& sat = j["controllers"]["pd_d_e"]["saturation"];
  EXPECT_GT(sat["leader"]["torque_ticks"].get<long>(), 0) << sat.dump();
  EXPECT_GT(sat["leader"]["force_ticks"].get<long>(), 0) << sat.dump();
  EXPECT_EQ(sat["follower"]["torque_ticks"].get<long>(), 0) << sat.dump();
  EXPECT_FALSE(sat["follower"].contains("force_ticks")) << sat.dump();
}

}  // namespace
