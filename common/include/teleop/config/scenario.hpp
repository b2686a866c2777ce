#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "teleop/config/json_reader.hpp"
#include "teleop/config/registry.hpp"
#include "teleop/control/controller.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "teleop/delay/ou_delay.hpp"
#include "teleop/delay/trace_delay.hpp"
#include "teleop/env/environment.hpp"
#include "teleop/env/force_sensor.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/sim/simulation.hpp"

namespace teleop::config {

using Vector = Eigen::VectorXd;

struct RobotSpec {
  std::string model;           // "planar2" | "planar" | "urdf"
  model::PlanarParams params;  // planar2, planar
  model::UrdfParams urdf;      // urdf: file (resolved), links, damping, gravity along −z
  /// urdf: the model as built and checked at load; make_robot clones it.
  std::shared_ptr<const model::KdlChain> kdl;
  /// The actuators' bounds (docs/models.md §7, docs/config.md "`leader`, `follower`"): the
  /// joints' torque limits (urdf: the URDF's <limit effort>; planar: kDefaultPlanarMaxTorque;
  /// robot.max_torque tightens either) and the leader's rendered-force limit.
  sim::ActuatorLimits limits;
  /// N·m: over 5× the largest joint torque of the paper scenario (9.3 N·m, docs/models.md §7).
  static constexpr double kDefaultPlanarMaxTorque = 50.0;
  /// N: over 2.5× the largest force rendered in the project's scenarios (38.5 N, the Panda).
  static constexpr double kDefaultMaxForce = 100.0;
  int dof() const { return kdl ? kdl->dof() : static_cast<int>(params.m.size()); }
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
  std::string type;  // "wall" | "plane" | "none"
  env::WallParams wall;
  env::PlaneParams plane;
};

/// Packet loss of one channel direction (docs/system.md, "Configuration additions"). Only the
/// channel process applies it; the batch simulator has no loss.
struct LossSpec {
  std::string model = "none";  // "none" | "bernoulli" | "gilbert_elliott"
  double p = 0.0;              // bernoulli: loss probability per sample
  // gilbert_elliott: two-state Markov chain stepped once per sample.
  double p_good_to_bad = 0.0, p_bad_to_good = 1.0, loss_good = 0.0, loss_bad = 1.0;
};

/// One direction's delay profile (docs/system.md, "The channel"; docs/config.md, "`delay`").
struct DelaySpec {
  std::string type;   // "constant" | "sines" | "trace" | "ou" | a registered type (registry.hpp)
  DelayMaker custom;  // a registered type: its configured maker (empty for the built-ins)
  double value = 0.0;                  // constant: s
  double mean = 0.0;                   // sines: s
  std::vector<delay::SineTerm> terms;  // sines
  std::string file;                    // trace: the CSV, resolved against the config's folder
  delay::TraceRows trace;              // trace: its rows, read and checked at load
  delay::TraceEnd trace_end = delay::TraceEnd::kHold;  // trace: "end": "hold" | "loop"
  delay::OuParams ou;                                  // ou (its seed is `seed` below)
  LossSpec loss;
  double duplicate = 0.0;  // probability that a forwarded sample is sent twice
  std::uint64_t seed = 1;  // of the loss and duplication draws, and of the ou path
};

/// The distributed runtime's settings (docs/system.md, "Configuration additions").
struct RuntimeSpec {
  bool clock_sync = true;         // "synchronized" (one-way t_rx − t_send) | "none" (RTT/2)
  double watchdog_timeout = 0.2;  // s without an accepted sample → safe-hold
  double rearm_time = 0.5;        // s of flowing samples before the coupling returns
  double rearm_ramp = 1.0;        // s over which the coupling is ramped back in
  int history_depth = 8;          // KEEP_LAST depth of the state topics
  // Sanity limits a received sample must respect (rad, rad/s, per joint): a remote state
  // beyond them is rejected as "joint_limits" and never reaches the controller.
  double joint_limit = 6.283185307179586;  // |q_i| ≤ 2π
  double velocity_limit = 100.0;           // |q̇_i| ≤ 100 rad/s
  // The most a received joint position may move from one accepted sample to the next
  // (rad), and the largest |force_i| a received sample may carry (N); beyond them:
  // "position_step", "force_limit".
  double position_step_limit = 0.2;
  double force_limit = 200.0;
  // The largest offset between two machines' clocks plus the network transit the delay
  // profiles do not model (s): the tolerance of the receive-side time windows (a sample's
  // t_send, its seq) and of the channel's release-time bounds (docs/runtime.md).
  double max_clock_offset = 0.1;
};

/// The device boundary (docs/config.md, "`device`"; docs/devices.md): which side's device
/// runs outside its endpoint (teleop-device or a driver), and the boundary's settings. In
/// `teleop sim` an external side is modelled: its command is computed once per tick from the
/// state measured at the tick and applied, held, command_delay_ticks ticks later.
struct DeviceSpec {
  bool leader_external = false;    // "leader": "internal" | "external"
  bool follower_external = false;  // "follower": "internal" | "external"
  int command_delay_ticks = 1;     // the boundary's delay as teleop sim models it (0..10)
  double command_timeout = 0.02;   // s without a valid command → the device holds
  double state_timeout = 0.005;    // s: older measured state is stale at the endpoint
  double phase = 0.5;              // the endpoint ticks phase·h after the device (0..0.9)
  std::string ros_namespace = "/teleop";  // ROS 2 namespace of the boundary topics
  double joint_states_rate = 100.0;       // Hz of each side's rt/…/joint_states; 0: off
  bool external(control::Role r) const {
    return r == control::Role::kLeader ? leader_external : follower_external;
  }
};

/// DDS Security (docs/config.md, "`security`"; docs/security.md): the PKI directory the
/// programs take their credentials from; "" = no security. --security DIR overrides it.
struct SecuritySpec {
  std::string dir;  // resolved against the config file's folder
};

/// A whole scenario (docs/config.md; the paper's: docs/simulation.md §6). Immutable once
/// loaded.
struct Scenario {
  std::string name;
  double duration = 0.0;        // s
  double control_period = 0.0;  // s
  int physics_substeps = 5;
  double gravity = 9.81;
  SideSpec leader, follower;
  /// controller.type: a name of the controller registry (teleop/config/registry.hpp).
  std::string controller_type;
  /// The gains of every type; .type is the built-in variant when controller_type is one.
  control::ControllerParams controller;
  OperatorSpec op;
  EnvironmentSpec environment;
  env::ForceSensorParams force_sensor;
  DelaySpec forward, backward;
  double stability_mu = 0.5;
  RuntimeSpec runtime;
  DeviceSpec device;
  SecuritySpec security;
  /// The cutting task's line on the plane (docs/config.md, "`cut`"): cut metrics when set.
  std::optional<sim::CutTask> cut;
  std::string source;   // file it was read from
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
/// The maker of the registered controller type `type` with the scenario's parameters (the
/// common gains and the object controller.<type>). Throws ConfigError for an unknown type
/// (at `--controller`) or bad parameters.
ControllerMaker make_controller_maker(const Scenario& s, const std::string& type);
/// One side's plant from the scenario: its robot, limits, operator model (leader) or
/// environment and sensor (follower).
sim::PlantParts make_plant_parts(const Scenario& s, control::Role role);
/// One side's device (docs/devices.md): the side's plant without a controller, driven by
/// sim::Endpoint::apply_command (teleop-device, the boundary model of teleop sim).
std::unique_ptr<sim::Endpoint> make_device(const Scenario& s, control::Role role);
/// The endpoint of one side with the scenario's controller of type `type` (a registered name).
std::unique_ptr<sim::Endpoint> make_endpoint(const Scenario& s, control::Role role,
                                             const std::string& type);
/// The batch simulator of the scenario with controller `type` on both sides.
sim::Simulation make_simulation(const Scenario& s, const std::string& type);

/// A ROS 2 namespace (design article "Topic and Service names"): "/" or "/name[/name…]",
/// each name of [A-Za-z0-9_], not starting with a digit, no "__" (device.namespace).
bool valid_ros_namespace(const std::string& ns);
/// The form valid_ros_namespace accepts, for the messages that refuse another.
extern const char* const kRosNamespaceForm;

}  // namespace teleop::config
