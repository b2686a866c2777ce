// teleop-cut-trajectory: makes the recorded operator trajectory of the Franka cutting
// experiment (config/experiment_panda_operator.csv; docs/models.md §10, "The operator's
// trajectory"). The paper recorded an operator on a haptic joystick; the project has no
// such recording, so it makes one: a cut along a line across the plate from right to
// left, pressing into it, with the operator's small tremor, turned into joint angles by
// KDL's inverse kinematics of the Panda seeded with the previous sample (so that the
// redundant arm moves continuously).
//
//   teleop-cut-trajectory URDF OUT.csv
//
// Every number of the path is a named constant below; the tremor's phases come from a
// seeded std::mt19937, so the output is the same on every run (tests/system/test_kdl.cpp checks
// that the shipped CSV is this program's output).
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <string>

#include "teleop/model/kdl_chain.hpp"
#include "teleop/util/exit_codes.hpp"

namespace {

using teleop::model::Vector;
using teleop::model::Vector3;

constexpr double kPi = 3.141592653589793;
// The plate (the scenario's plane) and the line on it, base frame (m).
constexpr double kPlateZ = 0.20;       // the plate's top surface
constexpr double kLineX = 0.50;        // the line runs along y at this x
constexpr double kLineStartY = -0.15;  // right (the robot's −y) …
constexpr double kLineEndY = 0.15;     // … to left
constexpr double kHover = 0.02;        // above the plate before and after
constexpr double kPress = 0.004;       // commanded depth below the surface
// Timeline (s): hold, descend, cut, lift, hold; 30 s in all.
constexpr double kDescendAt = 2.0, kCutAt = 5.0, kLiftAt = 25.0, kHoldAt = 27.0, kEnd = 30.0;
constexpr double kRate = 100.0;  // rows per second (the replay interpolates linearly)
// Tremor: three sines per axis at physiological-tremor frequencies, 0.15 mm each, random
// phases; plus a slow sway across the line (0.3 Hz, 1 mm).
constexpr double kTremorAmplitude = 0.15e-3;
constexpr double kTremorHz[3] = {7.3, 9.1, 11.7};
constexpr double kSwayAmplitude = 1.0e-3, kSwayHz = 0.3;
constexpr unsigned kSeed = 20190417;
// The arm's start posture: Franka's "ready" pose, whose tool orientation (pointing down) the
// whole path keeps.
const double kReady[7] = {0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4};

/// 0 → 1 with zero velocity and acceleration at both ends (minimum-jerk profile).
double smooth(double s) {
  if (s <= 0.0) return 0.0;
  if (s >= 1.0) return 1.0;
  return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

Vector3 nominal(double t) {
  const double up = kPlateZ + kHover, down = kPlateZ - kPress;
  double z = up;
  if (t >= kDescendAt && t < kLiftAt)
    z = up + (down - up) * smooth((t - kDescendAt) / (kCutAt - kDescendAt));
  if (t >= kLiftAt) z = down + (up - down) * smooth((t - kLiftAt) / (kHoldAt - kLiftAt));
  const double y =
      kLineStartY + (kLineEndY - kLineStartY) * smooth((t - kCutAt) / (kLiftAt - kCutAt));
  return {kLineX, y, z};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: teleop-cut-trajectory URDF OUT.csv\n";
    return teleop::kExitUsage;
  }
  try {
    teleop::model::UrdfParams p;
    p.file = argv[1];
    p.base_link = "panda_link0";
    p.tool_link = "cutting_head";
    const teleop::model::KdlChain arm(p);
    Vector q = Eigen::Map<const Vector>(kReady, 7);
    Vector3 x0;
    Eigen::Matrix3d down;
    arm.tool_pose(q, x0, down);

    std::mt19937 rng(kSeed);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * kPi);
    double phases[3][3];
    for (auto& axis : phases)
      for (double& ph : axis) ph = phase(rng);

    std::ofstream out(argv[2]);
    out << "# The Franka cutting experiment's operator trajectory, made by teleop-cut-trajectory\n"
           "# (tools/cut_trajectory.cpp) from config/robots/panda_cutting.urdf: a cut along\n"
           "# y at x = 0.50 m from y = -0.15 to 0.15 m, 4 mm into the plate at z = 0.20 m,\n"
           "# with tremor; joint angles by KDL inverse kinematics (docs/models.md §10).\n";
    out << "t";
    for (int i = 1; i <= 7; ++i) out << ",q_ref_" << i;
    out << "\n" << std::setprecision(10);
    const long rows = std::lround(kEnd * kRate);
    double worst = 0.0;
    for (long k = 0; k <= rows; ++k) {
      const double t = static_cast<double>(k) / kRate;
      Vector3 x = nominal(t);
      for (int a = 0; a < 3; ++a)
        for (int f = 0; f < 3; ++f)
          x[a] += kTremorAmplitude * std::sin(2.0 * kPi * kTremorHz[f] * t + phases[a][f]);
      x[0] += kSwayAmplitude * std::sin(2.0 * kPi * kSwayHz * t);
      Vector next;
      double angle = 0.0;
      const double err = arm.inverse_kinematics(x, down, q, next, &angle);
      worst = std::max(worst, err);
      if (!(err < 1e-6) || !(angle < 1e-5)) {
        std::cerr << "teleop-cut-trajectory: inverse kinematics failed at t = " << t
                  << " s (position error " << err << " m, orientation " << angle << " rad)\n";
        return teleop::kExitFailure;
      }
      q = next;
      out << t;
      for (int i = 0; i < 7; ++i) out << "," << q[i];
      out << "\n";
    }
    if (!out) {
      std::cerr << "teleop-cut-trajectory: cannot write " << argv[2] << "\n";
      return teleop::kExitFailure;
    }
    std::cerr << "wrote " << rows + 1 << " rows to " << argv[2] << " (largest IK position error "
              << worst << " m)\n";
    return 0;
  } catch (const teleop::model::UrdfError& e) {
    std::cerr << "teleop-cut-trajectory: " << e.what() << "\n";
    return teleop::kExitUsage;
  }
}
