// The two ends of a device boundary (docs/devices.md) as sim::Endpoint gives them: the
// endpoint side fed with the device's measured state (set_measured) and the device side
// without a controller (apply_command, apply_hold), on the paper's planar2 arms and on the
// URDF Panda through KDL.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "teleop/config/scenario.hpp"

namespace {

using namespace teleop;
using control::Role;

config::Scenario load(const char* file, const std::vector<std::string>& sets = {}) {
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/" + file, sets);
}

// The state a device measured is the tick state: the command equals the torque an
// endpoint with its own plant in that state applies, bit for bit.
TEST(DeviceBoundary, SetMeasuredGivesTheTorqueOfThePlantAtThatState) {
  for (Role role : {Role::kLeader, Role::kFollower}) {
    const config::Scenario s = load("paper.json");
    auto plant = config::make_endpoint(s, role, s.controller_type);
    auto remote_side = config::make_endpoint(
        s, role == Role::kLeader ? Role::kFollower : Role::kLeader, s.controller_type);
    auto ext = config::make_endpoint(s, role, s.controller_type);
    sim::StateSample a, b, remote;
    for (sim::StateSample* x : {&a, &b, &remote}) x->resize(2);
    remote_side->measure(0, 0.0, remote);
    for (long k = 0; k < 200; ++k) {
      const double t = 0.001 * static_cast<double>(k);
      plant->measure(k, t, a);
      ext->set_measured(k, t, a.q, a.qd, plant->measured_force(), b);
      EXPECT_EQ(b.q, a.q);
      EXPECT_EQ(b.force, a.force);
      plant->control(remote, 0.0, 0.0);
      ext->control(remote, 0.0, 0.0);
      ASSERT_EQ(ext->tau(), plant->tau()) << "tick " << k;
      plant->integrate(t);  // the plant moves; ext follows it through set_measured only
    }
    EXPECT_GT((plant->q() - s.leader.q0).norm() + (plant->q() - s.follower.q0).norm(), 0.0);
    EXPECT_EQ(ext->measured_force(), plant->measured_force());
  }
}

TEST(DeviceBoundary, ADeviceHasNoController) {
  const config::Scenario s = load("paper.json");
  auto dev = config::make_device(s, Role::kFollower);
  EXPECT_TRUE(dev->is_device());
  EXPECT_FALSE(config::make_endpoint(s, Role::kFollower, s.controller_type)->is_device());
}

// Efforts beyond the limits are clipped and counted; a wrong size or a NaN is refused.
TEST(DeviceBoundary, CommandsAreClippedCountedOrRefused) {
  const config::Scenario s = load("paper.json", {"follower.robot.max_torque=[1.0, 2.0]"});
  auto dev = config::make_device(s, Role::kFollower);
  sim::StateSample x;
  x.resize(2);
  dev->measure(0, 0.0, x);
  Eigen::VectorXd u(2);
  u << 0.5, -3.0;
  EXPECT_TRUE(dev->apply_command(u));
  EXPECT_EQ(dev->tau()[0], 0.5);
  EXPECT_EQ(dev->tau()[1], -2.0);
  EXPECT_EQ(dev->saturation().torque_ticks, 1);
  dev->integrate(0.0);
  dev->measure(1, 0.001, x);
  u << 0.25, 0.5;
  EXPECT_TRUE(dev->apply_command(u));
  EXPECT_EQ(dev->saturation().torque_ticks, 1);  // tick 1 within the limits
  Eigen::VectorXd bad(3);
  bad.setZero();
  EXPECT_FALSE(dev->apply_command(bad));
  u << std::numeric_limits<double>::quiet_NaN(), 0.0;
  EXPECT_FALSE(dev->apply_command(u));
  EXPECT_EQ(dev->tau()[0], 0.25);  // the last valid effort stays
  EXPECT_EQ(dev->tau()[1], 0.5);
}

// Runs a device for `ticks` ticks with the hold law or zero effort; the largest |q̇| seen.
double run_device(const config::Scenario& s, bool hold, long ticks) {
  auto dev = config::make_device(s, Role::kFollower);
  sim::StateSample x;
  x.resize(dev->dof());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(dev->dof());
  double vmax = 0.0;
  for (long k = 0; k < ticks; ++k) {
    const double t = s.control_period * static_cast<double>(k);
    dev->measure(k, t, x);
    vmax = std::max(vmax, x.qd.cwiseAbs().maxCoeff());
    if (hold)
      dev->apply_hold();
    else
      EXPECT_TRUE(dev->apply_command(zero));
    dev->integrate(t);
  }
  return vmax;
}

// The hold law compensates gravity (G(q_k) held over the tick): an arm at rest stays
// nearly at rest, while zero effort lets it fall. On planar2 (the generic RK4) and on the
// Panda through KDL (whose stepper leaves G out of the dynamics: the device's effort must
// put it back, KdlRef::motor_to_dynamics_raw).
TEST(DeviceBoundary, HoldCompensatesGravityZeroEffortFalls) {
  for (const char* file : {"paper.json", "experiment_panda.json"}) {
    SCOPED_TRACE(file);
    const config::Scenario s = load(file);
    const double held = run_device(s, true, 300);
    const double fallen = run_device(s, false, 300);
    EXPECT_LT(held, 1e-2);
    EXPECT_GT(fallen, 0.2);
  }
}

}  // namespace

// The boundary's stability limit (docs/control.md, "Gains behind the device boundary"): a
// joint of inertia J whose damping command −k q̇ is held over h and applied d ticks late is
// stable while k h / J < 2 sin(π / (2 (2d + 1))): 2, 1, 0.618 for d = 0, 1, 2. teleop sim's
// boundary model on the one-link loop (J = 1 kg·m², h = 1 ms, k = B, k_b = 4: its stiffness
// term k_b h² / J = 4·10⁻⁶ moves the bound by less than 10⁻⁵), the follower behind the
// boundary, 3 % below and above the bound, its torque limit raised so that nothing bounds
// the growth (with the default 50 N·m the unstable loop ends in a limit cycle at the limit).
class BoundaryStability : public ::testing::TestWithParam<int> {};

sim::SimulationResult one_link_behind_boundary(int d, double a) {
  const config::Scenario s =
      load("exact_one_link.json",
           {"duration=4", "device.follower=external", "follower.robot.max_torque=1e6",
            "device.command_delay_ticks=" + std::to_string(d),
            "controller.B=" + std::to_string(a * 1.0 / 0.001)});
  return config::make_simulation(s, s.controller_type).run(true);
}

// The largest |q̇_f| over the last second of a run's log.
double late_velocity(const sim::SimulationResult& r) {
  const sim::TrajectoryLog& log = *r.log;
  const sim::Columns cols(1);
  double v = 0.0;
  for (size_t i = log.rows() > 1000 ? log.rows() - 1000 : 0; i < log.rows(); ++i)
    v = std::max(v, std::abs(log.row(i)[cols.dqf]));
  return v;
}

TEST_P(BoundaryStability, StableJustBelowTheBoundGrowsJustAbove) {
  const int d = GetParam();
  const double bound = 2.0 * std::sin(M_PI / (2.0 * (2 * d + 1)));
  const sim::SimulationResult below = one_link_behind_boundary(d, 0.97 * bound);
  EXPECT_FALSE(below.diverged);
  EXPECT_LT(late_velocity(below), 0.01);  // rad/s: the slow coupling only
  const sim::SimulationResult above = one_link_behind_boundary(d, 1.03 * bound);
  // Grown from the start's 10⁻⁴ rad/s by orders of magnitude: a blow-up, or a bang-bang
  // cycle at the raised limit (d = 0: ±500 rad/s).
  EXPECT_GT(late_velocity(above), 1.0) << "d = " << d << ", k h / J = " << 1.03 * bound;
  // The plant inside the endpoint (no boundary): the same gains are stable.
  const config::Scenario s =
      load("exact_one_link.json",
           {"duration=4", "controller.B=" + std::to_string(1.03 * bound * 1000.0)});
  EXPECT_FALSE(config::make_simulation(s, s.controller_type).run(false).diverged);
}

INSTANTIATE_TEST_SUITE_P(DelayTicks, BoundaryStability, ::testing::Values(0, 1, 2));

// The hold's damping brakes a moving arm: the paper's follower, set moving by 0.3 s of a
// constant effort, then held with G(q) alone keeps coasting, with G(q) − 5 q̇ it stops.
TEST(DeviceBoundary, HoldDampingBrakesAMovingArm) {
  const config::Scenario s = load("paper.json");
  auto coast = [&](double damping) {
    auto dev = config::make_device(s, Role::kFollower);
    sim::StateSample x;
    x.resize(2);
    for (long k = 0; k < 600; ++k) {
      const double t = 0.001 * static_cast<double>(k);
      dev->measure(k, t, x);
      dev->apply_hold(k < 300 ? 0.0 : damping);
      if (k < 300) {
        Eigen::VectorXd u = dev->tau();
        u[0] += 0.05;  // N·m on the shoulder
        EXPECT_TRUE(dev->apply_command(u));
      }
      dev->integrate(t);
    }
    return dev->qd().norm();
  };
  const double coasting = coast(0.0), braked = coast(5.0);
  EXPECT_GT(coasting, 0.1);
  EXPECT_LT(braked, 1e-3 * coasting);
}
