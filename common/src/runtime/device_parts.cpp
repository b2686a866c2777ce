#include "device_parts.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <utility>

namespace teleop::runtime {

using control::Role;

double device_effort_plausible(const sim::ActuatorLimits& limits, int dof) {
  double largest = 0.0;
  for (int i = 0; i < dof && i < limits.torque.size(); ++i)
    if (std::isfinite(limits.torque[i])) largest = std::max(largest, limits.torque[i]);
  return largest > 0.0 ? 10.0 * largest : kPlausibleEffort;
}

DeviceCheckLimits device_command_limits(const config::Scenario& s, Role role) {
  const config::RobotSpec& robot = role == Role::kLeader ? s.leader.robot : s.follower.robot;
  DeviceCheckLimits lim;
  lim.dof = s.dof();
  lim.is_state = false;
  lim.effort_limit = device_effort_plausible(robot.limits, s.dof());
  lim.max_age = s.device.command_timeout;
  lim.takeover_after = s.device.command_timeout;
  return lim;
}

double device_hold_damping(model::RobotModel& robot, const Eigen::VectorXd& q0, double h) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(robot.mass_matrix(q0),
                                                           Eigen::EigenvaluesOnly);
  return eig.eigenvalues().minCoeff() / (2.0 * h);
}

std::vector<std::string> device_columns(Role role, int n) {
  std::vector<std::string> c{"t"};
  const char* side = role == Role::kLeader ? "l" : "f";
  auto group = [&](const std::string& name) {
    for (int i = 1; i <= n; ++i) c.push_back(name + "_" + std::to_string(i));
  };
  group(std::string("q") + side);
  group(std::string("dq") + side);
  group(std::string("tau") + side);  // the effort applied from t_k (clipped)
  group("cmd");                      // the newest accepted command as received
  if (role == Role::kFollower) {
    c.emplace_back("fe");
    c.emplace_back("fe_meas");
  }
  for (const char* x : {"state", "holding", "cmd_age_us", "wake_late_us"}) c.emplace_back(x);
  return c;
}

DeviceParts::DeviceParts(const config::Scenario& s, const DeviceRunOptions& o,
                         std::unique_ptr<transport::DeviceServerLink> device_link)
    : role(o.role),
      role_name(o.role == Role::kLeader ? "leader" : "follower"),
      program("teleop-device"),
      state_topic(transport::device_topic(s.device.ros_namespace, o.pair, role_name,
                                          transport::kMeasuredJs)),
      command_topic(
          transport::device_topic(s.device.ros_namespace, o.pair, role_name, transport::kServoJf)),
      csv_path(o.out_dir + "/" + role_name + "-device.csv"),
      json_path(o.out_dir + "/" + role_name + "-device.json"),
      plant(config::make_device(s, o.role)),
      force_direction(plant->environment() != nullptr ? plant->environment()->direction()
                                                      : model::Vector3::Zero()),
      link(std::move(device_link)),
      check(device_command_limits(s, o.role)),
      hold_damping(device_hold_damping(
          plant->robot(), o.role == Role::kLeader ? s.leader.q0 : s.follower.q0, s.control_period)),
      log(std::make_unique<CsvLogWriter>(csv_path, device_columns(o.role, s.dof()))) {}

}  // namespace teleop::runtime
