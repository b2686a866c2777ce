#pragma once

#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "teleop/config/json_reader.hpp"
#include "teleop/control/controller.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "teleop/env/environment.hpp"
#include "teleop/env/force_sensor.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/sim/endpoint.hpp"

namespace teleop::config {

using Vector = Eigen::VectorXd;

struct RobotSpec {
  std::string model;  // "planar2" | "planar"
  model::PlanarParams params;
  int dof() const { return static_cast<int>(params.m.size()); }
};

struct SideSpec {
  RobotSpec robot;
  Vector q0;  // rad; both sides start at rest
};

struct ReferenceSpec {
  std::string type;  // "sine" | "replay"
  Vector offset, amplitude;
  double omega = 0.0;
  std::string file;  // replay CSV, resolved against the config file's folder
};

struct OperatorSpec {
  double K = 0.0, B = 0.0;
  ReferenceSpec reference;
};

struct EnvironmentSpec {
  std::string type;  // "wall" | "none"
  env::WallParams wall;
};

struct DelaySpec {
  std::string type;  // "constant" | "sines"
  double value = 0.0;
  double mean = 0.0;
  std::vector<delay::SineTerm> terms;
};

/// A whole scenario (control.md §8, system.md "Configuration"). Immutable once loaded.
struct Scenario {
  std::string name;
  double duration = 0.0;        // s
  double control_period = 0.0;  // s
  int physics_substeps = 5;
  double gravity = 9.81;
  SideSpec leader, follower;
  control::ControllerParams controller;
  OperatorSpec op;
  EnvironmentSpec environment;
  env::ForceSensorParams force_sensor;
  DelaySpec forward, backward;
  double stability_mu = 0.5;
  std::string source;  // file it was read from
  nlohmann::json json;  // the document after overrides

  int dof() const { return leader.robot.dof(); }
  long ticks() const;  // K = round(duration / h)
};

/// Reads and validates a scenario file, applying `--set` overrides in order.
/// Throws ConfigError naming the field and the expected form.
Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// Validates an in-memory document (base_dir resolves relative file names).
Scenario parse_scenario(const nlohmann::json& j, const std::string& base_dir = ".");

// Factories: from a validated scenario to the objects of a run.
std::unique_ptr<model::RobotModel> make_robot(const RobotSpec& spec);
std::unique_ptr<delay::DelayProfile> make_delay(const DelaySpec& spec);
/// The endpoint of one side with the scenario's controller of type `type`.
std::unique_ptr<sim::Endpoint> make_endpoint(const Scenario& s, control::Role role,
                                             control::ControllerType type);

}  // namespace teleop::config
