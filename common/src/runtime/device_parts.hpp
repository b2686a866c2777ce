#pragma once

// What teleop-device is made of (docs/devices.md, "teleop-device"): one side's simulated
// device without a controller (the follower's arm with its environment and force sensor, or
// the leader's haptic device with the operator model), the device's end of the boundary
// (transport::DeviceServerLink), the check every effort command passes, the CSV log and the
// loop's histograms. All of it is built and sized here, before the loop (DeviceLoop,
// device_loop.hpp) starts.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/runtime/csv_log_writer.hpp"
#include "teleop/runtime/device_check.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/latency_histogram.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/transport/device_link.hpp"

namespace teleop::runtime {

/// The options of one teleop-device run (the command line, device_runner.cpp).
/// The options of one teleop-device run (the command line, device_runner.cpp):
/// <role>-device.csv and <role>-device.json in out_dir.
struct DeviceRunOptions : LoopRunOptions {
  control::Role role = control::Role::kFollower;
};

/// The check of the effort commands (is_state = false): dof, effort_limit the plausibility
/// bound device_effort_plausible(), max_age and takeover_after device.command_timeout.
DeviceCheckLimits device_command_limits(const config::Scenario& s, control::Role role);

/// |effort_i| beyond which a command is implausible, not merely beyond the actuators (N·m):
/// 10× the side's largest finite torque limit, kPlausibleEffort when no joint is bounded.
double device_effort_plausible(const sim::ActuatorLimits& limits, int dof);
inline constexpr double kPlausibleEffort = 1e4;  // N·m: 100× a Panda's largest joint limit

/// The damping of the hold once commands stopped (N·m·s/rad): λ_min(M(q0)) / (2h), a
/// quarter of the bound k h < 2 λ_min(M) within which a damping sampled once per tick is
/// stable (docs/control.md, "Gains behind the device boundary"). Before the first command
/// the device holds without (as teleop sim models it).
double device_hold_damping(model::RobotModel& robot, const Eigen::VectorXd& q0, double h);

/// The CSV columns of <role>-device.csv (docs/devices.md, "teleop-device").
std::vector<std::string> device_columns(control::Role role, int n);

struct DeviceParts {
  /// Builds the plant (the factories throw for a scenario they refuse), takes the link, opens
  /// DIR/<role>-device.csv (std::runtime_error if it cannot).
  DeviceParts(const config::Scenario& s, const DeviceRunOptions& o,
              std::unique_ptr<transport::DeviceServerLink> device_link);

  control::Role role;
  const char* role_name;    // "leader", "follower"
  std::string program;      // "teleop-device": the messages
  std::string state_topic;  // the ROS 2 names, for the messages
  std::string command_topic;
  std::string csv_path, json_path;  // DIR/<role>-device.csv, DIR/<role>-device.json

  std::unique_ptr<sim::Endpoint> plant;  // without a controller: apply_command()
  model::Vector3 force_direction;        // follower: the environment's line of action n̂
  std::unique_ptr<transport::DeviceServerLink> link;
  DeviceSampleCheck check;
  double hold_damping;  // device_hold_damping() of the plant at q0

  std::unique_ptr<CsvLogWriter> log;
  LatencyHistogram wake_late{100'000, 1.0};  // µs, 1 µs bins up to 100 ms
  LatencyHistogram tick_work{100'000, 1.0};  // µs from the wake-up to the end of the tick
  /// µs from a state's stamp to the reception of the command that echoes it.
  LatencyHistogram command_latency{100'000, 1.0};
};

}  // namespace teleop::runtime
