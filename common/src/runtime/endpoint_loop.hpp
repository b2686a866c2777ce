#pragma once

// The endpoint's control loop (docs/runtime.md, "One tick"): one object over the endpoint's
// parts (endpoint_parts.hpp) whose tick() runs the steps of one control period. run() is the
// real-time loop of teleop-leader / teleop-follower: sleep to each absolute deadline, tick;
// a test, or another front end with a clock of its own, calls tick() itself.
//
// The plant is read in one place, measure_plant() (step 2), and advanced in one place,
// integrate_plant() (step 7): the seam at which a device replaces the simulated plant. With
// the device external (docs/devices.md) measure_plant() takes the device's measured state,
// the tick sends the command after its own sample, integrate_plant() does nothing, and the
// deadlines lie device.phase·h after the device's ticks.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>

#include "teleop/runtime/endpoint_parts.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

/// What the tick shares with the status reporter: written by the tick with relaxed stores,
/// read at 10 Hz. A report may mix two consecutive ticks; nothing decides on it.
struct LiveStatus {
  std::atomic<std::uint8_t> mode{transport::kWireStarting}, fault{kFaultNone};
  std::atomic<double> run_time{0.0}, coupling{1.0}, delay{0.0}, tracking_error{0.0};
  std::atomic<std::uint64_t> ticks{0}, overruns{0}, rejected{0}, safe_holds{0}, lost{0};

  /// The reporter's part: the newest values into a report.
  void fill(transport::StatusReport& r) const noexcept;
  /// The loop's part, once a tick (overruns are stored as they happen): mode_now is the
  /// endpoint's (the protocol's, or safe-hold while the device's state is not valid);
  /// device_holds the safe-hold entries for the device beside the protocol's.
  void publish(const PeerProtocol& p, std::uint8_t mode_now, std::uint8_t fault_now, double t,
               double coupling_now, double delay_now, double error, long ticks_run,
               std::uint64_t device_holds) noexcept;
};

/// Run time 0 of a run, fixed once the link matched (wait_for_start, endpoint_start.hpp).
struct TimeOrigin {
  std::int64_t mono_t0 = 0;  // CLOCK_MONOTONIC ns of run time 0
  std::int64_t real_t0 = 0;  // CLOCK_REALTIME ns of run time 0
  long first_tick = 0;       // k0: > 0 when the link matched after --start-at
};

class EndpointLoop {
 public:
  /// Ticks k = origin.first_tick .. round(o.duration / h) of the scenario's period h over
  /// `parts`, which must outlive the loop; stops early when `stop` is set. Allocates the
  /// loop's own state here, never in tick().
  EndpointLoop(EndpointParts& parts, const config::Scenario& s, const EndpointRunOptions& o,
               const TimeOrigin& origin, const std::atomic<bool>& stop);

  /// The real-time loop: wait_for_deadline() then tick(), until tick() returns false.
  void run() noexcept;

  /// Step 1: sleeps to the absolute deadline of the next tick, mono_t0 + k·h (+ phase·h with
  /// the device external; the last spin_us busy-waiting); returns the CLOCK_MONOTONIC time
  /// it woke (ns).
  std::int64_t wait_for_deadline() noexcept;

  /// Steps 2–7 of tick k (measure, receive, modes and control, publish, log and status,
  /// integrate), woken at `woke_ns` (CLOCK_MONOTONIC; deadline() for a caller with its own
  /// clock: no lateness). Returns true when the next tick follows, false when the run ends
  /// at this one: the last tick, the plant diverged, or stop was set (then the plant is not
  /// integrated). Never allocates, locks or throws (the middleware's own publish call aside:
  /// docs/runtime.md, "One tick").
  bool tick(std::int64_t woke_ns) noexcept;

  /// The final sample with mode "stopped" that tells the remote side the run ended: the last
  /// tick's state, seq one after it.
  void send_stopped() noexcept;

  std::int64_t deadline() const noexcept { return origin_.mono_t0 + k_ * h_ns_ + phase_ns_; }
  long k() const noexcept { return k_; }  // the tick that runs next (the last one, at the end)
  long ticks_run() const noexcept { return ticks_run_; }
  double run_time() const noexcept { return static_cast<double>(k_) * h_; }  // s, t_k
  const TimeOrigin& origin() const noexcept { return origin_; }
  const LiveStatus& live() const noexcept { return live_; }
  std::uint8_t fault() const noexcept { return fault_; }  // WireFault, at the last tick
  /// The mode this side announces (WireMode): the protocol's, or safe-hold while the
  /// external device's state is not valid (DeviceGuard).
  std::uint8_t mode() const noexcept { return mode_; }
  /// Run time the credentials expire (s; +inf without), and when the peer was last heard.
  double expired_at() const noexcept { return expired_at_; }
  double last_heard() const noexcept { return last_heard_; }
  std::uint64_t session() const noexcept { return tx_.session; }
  std::uint64_t overruns() const noexcept { return overruns_; }
  std::uint64_t publish_failures() const noexcept { return publish_failures_; }
  std::uint64_t late_unpublished() const noexcept { return late_unpublished_; }
  // The device boundary (external device): commands sent and refused by the middleware,
  // and the joint_states samples.
  std::uint64_t commands_sent() const noexcept { return commands_sent_; }
  std::uint64_t command_failures() const noexcept { return command_failures_; }
  std::uint64_t joint_states_sent() const noexcept { return joint_states_sent_; }
  std::uint64_t joint_states_failures() const noexcept { return joint_states_failures_; }
  bool diverged() const noexcept { return diverged_; }
  bool interrupted() const noexcept { return interrupted_; }

 private:
  void measure_plant(long k, double t, std::int64_t now_real) noexcept;   // 2: the state at t_k
  void measure_device(long k, double t, std::int64_t now_real) noexcept;  // 2: external
  void receive(double t) noexcept;                   // 3: the protocol, the zero-order hold
  double update_modes(double t) noexcept;            // 4: the mode machine; the coupling
  void control(double t, double coupling) noexcept;  // 4: held torques
  void publish(long k, double late_us) noexcept;     // 5: the own sample
  void send_command() noexcept;                      // 5: external: the torque to the device
  void publish_joint_states(long k) noexcept;        // 5: <side>/joint_states
  void log_and_status(double t, double coupling, double late_us) noexcept;  // 6
  void integrate_plant(double t) noexcept;  // 7: the plant over [t_k, t_k + h]

  EndpointParts& p_;
  const std::atomic<bool>& stop_;
  const TimeOrigin origin_;
  const double h_;
  const std::int64_t h_ns_, spin_ns_;
  const std::int64_t phase_ns_;          // device.phase·h with the device external, else 0
  const std::int64_t state_timeout_ns_;  // device.state_timeout
  const long last_k_;                    // K = round(duration / h)
  const double watchdog_timeout_;        // s, also the publish lateness bound (half of it)
  const bool know_rate_;  // the channel's profile shares our time origin (--start-at)
  const double expired_at_;

  long k_, ticks_run_ = 0;
  sim::StateSample own_;
  Eigen::VectorXd q_hold_;  // the position held in safe-hold
  transport::WireState rx_, best_, tx_;
  double hold_since_ = -1.0, last_heard_ = -1.0;  // run times of the last hold, the last sample
  std::uint8_t fault_ = kFaultNone, mode_ = transport::kWireStarting;
  bool held_ = false;  // in safe-hold (either cause) at the last tick
  // The external device's state and the command: the newest accepted state, whether one
  // came at this tick (a command is sent for it) and is fresh, the measured state held.
  transport::DeviceJoints js_rx_, js_best_, cmd_, js_out_;
  transport::DeviceWrench wrench_rx_;
  Eigen::VectorXd q_meas_, qd_meas_;
  double force_meas_ = 0.0;
  bool new_state_ = false, fresh_ = false;
  std::uint64_t commands_sent_ = 0, command_failures_ = 0;
  std::uint64_t joint_states_sent_ = 0, joint_states_failures_ = 0;
  std::uint64_t overruns_ = 0, publish_failures_ = 0, late_unpublished_ = 0;
  bool diverged_ = false, interrupted_ = false;
  LiveStatus live_;
};

}  // namespace teleop::runtime
