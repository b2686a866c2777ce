#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleop/control/controller.hpp"
#include "teleop/control/stability.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "teleop/model/robot_model.hpp"
#include "teleop/sim/cut_metrics.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/sim/metrics.hpp"
#include "teleop/sim/trajectory_log.hpp"

namespace teleop::sim {

/// How often each side's actuator limits acted in a run (docs/models.md §7).
struct RunSaturation {
  SaturationCounts leader, follower;
};

struct SimulationResult {
  std::string controller;  // the controller type's name (teleop/config/registry.hpp)
  Metrics metrics;
  control::ChannelStability forward, backward;
  double wall_time_s = 0.0;  // the tick loop only: no config, no file output
  long ticks = 0;            // K; rows 0..K were computed
  bool interrupted = false;  // stopped early by the stop flag (rows 0..ticks are valid)
  /// The integration blew up (a joint velocity not finite or above kDivergedVelocity);
  /// the run stopped there: rows 0..ticks are valid, the last one shows the blow-up.
  bool diverged = false;
  /// The run's TickMonitor ended it (a sweep's verdict: docs/sweep.md); rows 0..ticks valid.
  bool stopped_by_monitor = false;
  std::optional<TrajectoryLog> log;
  /// The scenario's cutting task (SimulationSetup::cut): its metrics, and with the log the
  /// follower's tool path (CutPath: t, x, y, z, F_e, cutting per tick).
  std::optional<CutMetrics> cut;
  CutPath cut_path;
  RunSaturation saturation;
};

/// Fixed-capacity store of one side's sent samples, indexed by sequence number: the
/// in-memory delay line of the batch simulator (the channel process plays this role in
/// a distributed run). Capacity comes from the profile's upper bound.
class DelayLine {
 public:
  DelayLine(int dof, double max_delay, double period);
  StateSample& slot(long seq) noexcept { return ring_[static_cast<size_t>(seq % cap_)]; }
  /// The sample with index max(0, floor((t_k − d(t_k))/h + 1e-9)), docs/simulation.md §3.
  /// fresh: this index is due (t − d ≥ its send time) and newer than any before, i.e. a
  /// sample "arrived" at this tick; only those feed the delay estimator.
  const StateSample& received(long k, double t, double d, double h, bool& fresh) noexcept;
  /// Room in every slot for the sender's FLS memberships (FlsMemberships), sets per input.
  void carry_fls(int dof, int sets) {
    for (StateSample& s : ring_) s.fls.resize(dof, sets);
  }

 private:
  long cap_;
  std::vector<StateSample> ring_;
  long newest_ = -1;
};

/// One side of the batch simulator, its plant inside the endpoint or behind a device
/// boundary (docs/simulation.md, "The device boundary"). With a device: the device
/// measures, the endpoint takes that state (Endpoint::set_measured), and the endpoint's
/// command of tick k (its tau(), the whole torque at the tick state) is applied by the
/// device over [t_{k+d}, t_{k+d+1}], d = delay_ticks; before the first command (k < d) the
/// device holds (Endpoint::apply_hold: G(q_k)). Sized at construction; no allocation after.
class BoundarySide {
 public:
  /// device: null for the plant inside the endpoint (then every call is the endpoint's own).
  BoundarySide(Endpoint& endpoint, Endpoint* device, int delay_ticks);
  /// Step 1: the side's sample of tick k.
  void measure(long k, double t, StateSample& out) noexcept;
  /// After control()/hold() of tick k: the device's effort over the coming integration.
  void command(long k) noexcept;
  Endpoint& endpoint() const noexcept { return endpoint_; }
  /// What integrates: the device, or the endpoint itself.
  Endpoint& plant() const noexcept { return device_ ? *device_ : endpoint_; }
  /// The follower's true contact force F_e at the last measure (the device's physics).
  double true_force() const noexcept { return plant().true_force(); }
  /// The endpoint's clipped commands and the device's clipped holds.
  SaturationCounts saturation() const noexcept;

 private:
  Endpoint& endpoint_;
  Endpoint* device_;
  int d_;
  std::vector<Vector> commands_;  // ring of the last d + 1 commands, tick k at k mod (d + 1)
  StateSample measured_;          // the device's sample of the tick
};

/// Watches each tick's state after its metrics (a sweep's stability verdict, docs/sweep.md);
/// returning false ends the run there. Called in the tick loop: must not allocate or throw.
class TickMonitor {
 public:
  virtual ~TickMonitor() = default;
  virtual bool observe(long k, double t, const Endpoint& leader,
                       const Endpoint& follower) noexcept = 0;
};

/// The parts of one batch run, built from a scenario by config::make_simulation (the
/// simulator itself knows nothing of configuration files).
struct SimulationSetup {
  std::unique_ptr<Endpoint> leader, follower;
  std::unique_ptr<delay::DelayProfile> forward, backward;  // d(t) of each direction
  /// The leader's kinematics, applied to its state as received by the follower: the
  /// leader side of the energy comparison (docs/simulation.md §4).
  std::unique_ptr<model::RobotModel> leader_kinematics;
  std::string controller;            // the controller type's name, for the result
  control::ControllerParams params;  // the delay-rate estimator's cut-off, the FLS size
  double theorem1_bound = 0.0;       // s, Theorem 1's bound for the type (NaN: none)
  double duration = 0.0;             // s
  double period = 0.0;               // h, s
  double stability_mu = 0.5;         // μ of Theorem 1
  std::optional<CutTask> cut;        // the cutting task's line, when the scenario has one
  /// The device boundary (docs/simulation.md, "The device boundary"): a side with a device
  /// here runs its plant in it (an Endpoint without a controller) and its endpoint, fed
  /// with the device's measured state, sends one command per tick, applied
  /// command_delay_ticks ticks later and held over the tick. Null: the plant inside.
  std::unique_ptr<Endpoint> leader_device, follower_device;
  int command_delay_ticks = 1;  // d ≥ 0 (the scenario's device.command_delay_ticks)
};

/// The batch simulator of docs/simulation.md §2: two endpoints, two delay lines, one thread.
/// Deterministic: the same setup gives the same numbers. One run per instance (the run
/// advances the endpoints' state).
class Simulation {
 public:
  /// rad/s: far beyond any arm; reaching it means the 5-sub-step RK4 is unstable for the
  /// gains and inertias (raise physics_substeps or lower kd/B).
  static constexpr double kDivergedVelocity = 1e3;

  /// Throws std::invalid_argument if a part is missing.
  explicit Simulation(SimulationSetup setup);
  /// keep_log: store every row (the CSV); progress(k, K) is called every 5 % of the run;
  /// a set *stop ends the run after the current tick (Ctrl-C keeps what was computed).
  /// Throws std::logic_error when called a second time.
  SimulationResult run(bool keep_log, const std::function<void(long, long)>& progress = nullptr,
                       const std::atomic<bool>* stop = nullptr);
  /// Called at every tick of run() from now on; nullptr: none. Not owned.
  void set_monitor(TickMonitor* monitor) noexcept { monitor_ = monitor; }

 private:
  SimulationSetup s_;
  TickMonitor* monitor_ = nullptr;
  bool ran_ = false;
};

}  // namespace teleop::sim
