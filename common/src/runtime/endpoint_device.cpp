#include "teleop/runtime/endpoint_device.hpp"

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "teleop/config/limits.hpp"

namespace teleop::runtime {

// The scenario holds a URDF arm's joint names and base_link to the bound the boundary carries.
static_assert(transport::kMaxNameBytes == config::limits::kMaxNameBytes);

namespace {

// The names a sample of this side carries: the URDF's moving joints, else joint1..jointN.
std::vector<std::string> joint_names(const config::RobotSpec& robot, int dof) {
  if (robot.kdl) return robot.kdl->joint_names();
  std::vector<std::string> names;
  for (int i = 1; i <= dof; ++i) names.push_back("joint" + std::to_string(i));
  return names;
}

}  // namespace

transport::DeviceEndpoint device_boundary(const config::Scenario& s, control::Role role,
                                          std::uint32_t pair) {
  const bool leader = role == control::Role::kLeader;
  const config::RobotSpec& robot = leader ? s.leader.robot : s.follower.robot;
  transport::DeviceEndpoint where;
  where.ros_namespace = s.device.ros_namespace;
  where.pair = pair;
  where.side = leader ? "leader" : "follower";
  where.joint_names = joint_names(robot, s.dof());
  if (robot.kdl) where.base_frame = robot.urdf.base_link;
  return where;
}

DeviceCheckLimits device_state_limits(const config::Scenario& s) {
  DeviceCheckLimits lim;
  lim.dof = s.dof();
  lim.is_state = true;
  lim.position_limit = s.runtime.joint_limit;
  lim.velocity_limit = s.runtime.velocity_limit;
  lim.effort_limit = std::numeric_limits<double>::infinity();
  lim.max_age = s.device.state_timeout;
  lim.takeover_after = kDeviceTakeoverTimeouts * s.device.state_timeout;
  return lim;
}

DeviceGuard::Step DeviceGuard::update(bool fresh, double t) noexcept {
  Step step;
  lost_ = !fresh;
  if (fresh)
    last_fresh_t_ = t;
  else
    ++missing_;
  switch (mode_) {
    case Mode::kStarting:
      if (fresh)
        mode_ = Mode::kValid;
      else if (t >= state_timeout_)
        enter_hold(t, step);
      break;
    case Mode::kValid:
      if (!fresh) enter_hold(t, step);
      break;
    case Mode::kHold:
      if (!fresh) {
        flowing_since_ = -1.0;
      } else {
        if (flowing_since_ < 0.0) flowing_since_ = t;
        if (t - flowing_since_ >= rearm_time_) {
          mode_ = Mode::kValid;
          ramp_start_ = t;
          step.rearm_started = true;
        }
      }
      break;
  }
  if (mode_ == Mode::kValid && ramp_start_ >= 0.0) {
    coupling_ = rearm_ramp_ > 0.0 ? std::min(1.0, (t - ramp_start_) / rearm_ramp_) : 1.0;
    if (coupling_ >= 1.0) ramp_start_ = -1.0;
  }
  return step;
}

void DeviceGuard::enter_hold(double t, Step& step) noexcept {
  mode_ = Mode::kHold;
  coupling_ = 0.0;
  ramp_start_ = -1.0;
  flowing_since_ = -1.0;
  held_since_ = t;
  ++entries_;
  step.entered_hold = true;
}

const char* device_guard_mode_name(DeviceGuard::Mode m) noexcept {
  switch (m) {
    case DeviceGuard::Mode::kStarting:
      return "starting";
    case DeviceGuard::Mode::kValid:
      return "valid";
    case DeviceGuard::Mode::kHold:
      return "hold";
  }
  return "hold";
}

}  // namespace teleop::runtime
