#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>

#include "teleop/control/controller.hpp"
#include "teleop/env/environment.hpp"
#include "teleop/env/force_sensor.hpp"
#include "teleop/env/operator_model.hpp"
#include "teleop/model/robot_model.hpp"

namespace teleop::sim {
namespace detail {
class PlantStepper;
struct PlantStepperInputs;
}  // namespace detail

using Vector = Eigen::VectorXd;
using control::Role;

/// What a side sends once per tick (docs/system.md, "Wire types", without the wire).
struct StateSample {
  long seq = 0;      // sender's tick index
  double t = 0.0;    // sender's tick time (s)
  Vector q, qd;      // rad, rad/s
  double force = 0;  // follower: measured contact force F̂_e; leader: rendered force (N)
  /// The sender's wave variable per joint (control::WaveController; zeros otherwise).
  Vector wave;
  /// The sender's port energy for the remote passivity observer (J; control::TdpaController).
  double energy = 0.0;
  /// The sender's FLS memberships of (qd, q), batch simulator only (never on the wire):
  /// sized by the simulator when the controller has an FLS, invalid otherwise.
  control::FlsMemberships fls;
  void resize(int dof) {
    q = Vector::Zero(dof);
    qd = Vector::Zero(dof);
    wave = Vector::Zero(dof);
  }
};

/// The bounds of what one side's actuators can apply (docs/models.md §7): every torque the
/// side's motors apply is clipped to ±torque_i, and the leader's device renders at most
/// `force` (N) to the operator's hand.
struct ActuatorLimits {
  /// N·m per joint, each > 0 (+inf: that joint unbounded); empty: no joint bounded.
  Vector torque;
  /// Leader: the largest |F_h*| its device renders (N); +inf: unbounded. Unused at the follower.
  double force = std::numeric_limits<double>::infinity();
};

/// How often one side's limits acted: the ticks in which a joint torque was clipped (at the
/// tick state or at any RK4 stage of the tick's integration) and, at the leader, the ticks
/// whose rendered force was clipped.
struct SaturationCounts {
  long torque_ticks = 0;
  long force_ticks = 0;
};

/// What the physical side of an endpoint is made of: the leader's device is driven by
/// the operator model, the follower's robot touches an environment through a sensor.
struct PlantParts {
  std::unique_ptr<model::RobotModel> robot;
  std::unique_ptr<env::ImpedanceOperator> op;     // leader only
  std::unique_ptr<env::Environment> environment;  // follower only
  std::unique_ptr<env::ForceSensor> sensor;       // follower only
  /// Leader: the line of action n̂ of the follower's environment, along which it renders
  /// the received force (docs/controllers.md §1); the follower uses its environment's.
  model::Vector3 force_direction = model::Vector3::UnitX();
  ActuatorLimits limits;
};

/// One endpoint = plant + controller + the port to the remote side (docs/simulation.md §2).
/// The batch simulator and the distributed programs run this same step code:
///   measure(t_k) → control(remote sample) → integrate(t_k, h).
/// Every torque the plant receives passes the side's ActuatorLimits (docs/models.md §7).
/// Everything is sized at construction; the three steps do not allocate.
///
/// The two ends of a device boundary (docs/devices.md) are Endpoints too:
/// - the endpoint side with an external device: set_measured(state from the device) →
///   control()/hold() → tau(), the command to send; integrate() is not called;
/// - the device side, built without a controller: measure() → apply_command(effort) (or
///   apply_hold()) → integrate(), the effort held constant over the tick.
class Endpoint {
 public:
  Endpoint(Role role, PlantParts parts, std::unique_ptr<control::Controller> controller,
           const Vector& q0, double period, int substeps);
  /// A device: the plant alone, no controller (docs/devices.md). The plant integrates the
  /// commanded effort (apply_command) held constant over each integrate(); the environment,
  /// the operator model and the sensor are its physics as in the constructor above.
  /// control() and hold() do nothing on a device; controller() must not be called.
  Endpoint(Role role, PlantParts parts, const Vector& q0, double period, int substeps);
  ~Endpoint();
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;

  /// Step 1: sample the local state at t (and, at the follower, the force sensor).
  void measure(long k, double t, StateSample& out) noexcept;
  /// Step 1 at the endpoint side of a device boundary, instead of measure(): the state q, q̇
  /// the device measured at t_k (sizes dof(); the caller checked them, DeviceSampleCheck)
  /// becomes the tick state, and at the follower `force` is the measured contact force F̂_e
  /// (measured_force() and true_force() both return it; the leader ignores it). `out` is
  /// filled as measure() fills it. Then control()/hold() as usual; tau() is the command.
  void set_measured(long k, double t, const Vector& q, const Vector& qd, double force,
                    StateSample& out) noexcept;
  /// Steps 2–3: the held torque from the remote sample as received. The leader renders
  /// the received force clipped to its device's limit (limits().force).
  /// delay_rate_true: ḋ of the remote data's channel if known (NaN otherwise);
  /// delay_rate_estimated: the estimate from measured delays.
  /// sent: this tick's own sample, to hand this side's FLS memberships over with it (the
  /// batch simulator; null: not handed over; no effect without an FLS) and to put this
  /// tick's wave variable into (outputs().wave_tx otherwise).
  void control(const StateSample& remote, double delay_rate_true, double delay_rate_estimated,
               StateSample* sent = nullptr) noexcept;
  /// Safe-hold and re-arm (docs/system.md, "Endpoint behaviour under faults"), after control()
  /// or instead of it: the torque becomes coupling·(controller's) + (1 − coupling)·(safe
  /// hold's), blended in tau_held, kv and kp (τ is linear in them, so τ itself blends).
  /// Safe hold: follower τ = k_b (q_hold − q) − (k_d + B) q̇ + G(q), holding q_hold with
  /// gravity compensation and damping; leader τ = −(k_d + B) q̇ + G(q), no coupling force
  /// and no rendered force. coupling ≤ 0: the controller's last output is ignored (call
  /// this without control() in safe-hold, so the controller's adaptation stays frozen).
  void hold(double coupling, const Vector& q_hold) noexcept;
  /// Step 5: integrate the plant over [t, t + h] with `substeps` RK4 sub-steps; the held
  /// part is constant, the local part and the interaction re-evaluated at each stage, and
  /// the motors' torque (held + local part) clipped to the joints' limits at each stage.
  void integrate(double t) noexcept;
  /// Device side: the effort (N·m per joint) the plant's motors apply over the next
  /// integrate(), held constant, clipped to limits().torque (counted in saturation()).
  /// False, and nothing applied (the last effort stays), when its size is not dof() or a
  /// value is not finite. tau() returns the effort as applied (clipped).
  bool apply_command(const Vector& effort) noexcept;
  /// Device side, when no valid command is live (docs/devices.md, "Safety"): the effort
  /// becomes G(q) − damping·q̇ at the state of the last measure(), held over the tick
  /// (clipped and counted as a command). damping = 0: gravity compensation alone, the
  /// joints' own damping (the model's) the only one. A damping k (N·m·s/rad) brakes the
  /// arm; sampled once per tick it is stable while k h < 2 λ_min(M) (docs/control.md,
  /// "Gains behind the device boundary", d = 0).
  void apply_hold(double damping = 0.0) noexcept;
  /// Whether this is a device (built without a controller).
  bool is_device() const noexcept { return !controller_; }
  /// a.integrate(t) and b.integrate(t) with the same numbers, interleaved when both plants
  /// are of one model type (the batch simulator: about 1.7× faster on this machine).
  static void integrate_pair(Endpoint& a, Endpoint& b, double t) noexcept;

  Role role() const noexcept { return role_; }
  int dof() const noexcept { return n_; }
  const Vector& q() const noexcept { return q_; }
  const Vector& qd() const noexcept { return qd_; }
  /// Torque applied at the tick state: held + local part + G(q), clipped to the limits
  /// (N·m): at the endpoint side of a boundary the command to send; on a device the effort.
  const Vector& tau() const noexcept { return tau_tick_; }
  const control::ControlOutputs& outputs() const noexcept { return out_; }
  /// Leader: the force rendered at the last control()/hold() (N), sent to the follower.
  double rendered_force() const noexcept { return rendered_force_; }
  /// The ticks so far in which this side's limits acted (the current tick included).
  SaturationCounts saturation() const noexcept {
    return {counts_.torque_ticks + (torque_clipped_ ? 1 : 0),
            counts_.force_ticks + (force_clipped_ ? 1 : 0)};
  }
  const ActuatorLimits& limits() const noexcept { return parts_.limits; }
  /// Follower: the true contact force F_e and the sensor's reading at the last measure().
  double true_force() const noexcept { return fe_true_; }
  double measured_force() const noexcept { return fe_meas_; }
  model::RobotModel& robot() noexcept { return *parts_.robot; }
  const env::Environment* environment() const noexcept { return parts_.environment.get(); }
  const control::Controller& controller() const noexcept { return *controller_; }

 private:
  Role role_;
  PlantParts parts_;
  std::unique_ptr<control::Controller> controller_;
  int n_;
  double h_;
  int substeps_;
  Vector q_, qd_;
  control::ControlOutputs out_;
  control::ControlInputs in_;
  Vector jt_force_, tau_tick_, g_;
  std::unique_ptr<detail::PlantStepper> stepper_;  // RK4 over the plant, per model type
  double fe_true_ = 0.0, fe_meas_ = 0.0, rendered_force_ = 0.0;
  /// The constructors' common checks and sizing; effort_input: a device's plant.
  void init(const Vector& q0, bool effort_input);
  /// The counts of the tick that ended (a new tick begins: measure(), set_measured()).
  void begin_tick() noexcept;
  /// `out` from the tick state and out.force (set by the caller).
  void fill_sample(long k, double t, StateSample& out) const noexcept;
  /// The plant's inputs over the next integrate(): the held part and local gains of the
  /// controller, or a device's effort (tau_tick_) with no local part.
  detail::PlantStepperInputs plant_inputs() noexcept;
  /// The received force the leader renders, within the device's limit (docs/models.md §7).
  double bounded_remote_force(double f) noexcept;
  /// tau_tick_ from out_ and g_ at the tick state, clipped to the joints' limits.
  void set_tick_torque() noexcept;
  bool torque_limited_ = false;  // some joint has a finite limit
  // This tick's saturation, counted into counts_ when the next tick begins (measure()).
  bool torque_clipped_ = false, force_clipped_ = false;
  SaturationCounts counts_;
};

}  // namespace teleop::sim
