#pragma once

// teleop-device's loop (docs/devices.md, "Timing" and "teleop-device"): one side's simulated
// device at period h on absolute CLOCK_MONOTONIC deadlines t_k = k·h. Tick k measures the
// plant and publishes the state (measured_js, at the follower measured_cf), takes every
// waiting effort command through the check, applies the newest accepted one (or holds when
// none was valid for device.command_timeout) and integrates it over [t_k, t_{k+1}].

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>

#include "device_parts.hpp"
#include "teleop/runtime/endpoint_loop.hpp"

namespace teleop::runtime {

/// One hold: commands stopped (none valid for device.command_timeout) after some had come.
struct DeviceHold {
  double from = 0.0;          // run time the hold began (s)
  double last_command = 0.0;  // run time of the tick that took the last valid command before
  double to = -1.0;           // run time commands were applied again; < 0: held to the end
};

class DeviceLoop {
 public:
  static constexpr std::size_t kMaxHolds = 32;  // episodes kept for the summary (all counted)

  /// Ticks k = origin.first_tick .. round(o.duration / h) over `parts`, which must outlive the
  /// loop; stops early when `stop` is set. Sizes everything here, never in tick().
  DeviceLoop(DeviceParts& parts, const config::Scenario& s, const DeviceRunOptions& o,
             const TimeOrigin& origin, const std::atomic<bool>& stop);

  /// wait_for_deadline() then tick(), until tick() returns false.
  void run() noexcept;
  /// Sleeps to mono_t0 + k·h (the last spin_us busy-waiting); the CLOCK_MONOTONIC wake time.
  std::int64_t wait_for_deadline() noexcept;
  /// Tick k woken at woke_ns: measure and publish, take and check the commands, apply or
  /// hold, publish the operating state on change and at 10 Hz, log, integrate. False when
  /// the run ends at this tick (the last one, the plant diverged, or stop: not integrated).
  /// Never allocates, locks or throws.
  bool tick(std::int64_t woke_ns) noexcept;
  /// The run is over: publishes operating_state DISABLED.
  void finish() noexcept;

  std::int64_t deadline() const noexcept { return origin_.mono_t0 + k_ * h_ns_; }
  long k() const noexcept { return k_; }
  long ticks_run() const noexcept { return ticks_run_; }
  double run_time() const noexcept { return static_cast<double>(k_) * h_; }
  const TimeOrigin& origin() const noexcept { return origin_; }
  transport::DeviceState state() const noexcept { return state_; }
  /// Run time of the first tick that applied a command (s; < 0: none ever did).
  double first_command() const noexcept { return first_command_; }
  std::uint64_t commands_taken() const noexcept { return taken_; }
  std::uint64_t ticks_commanded() const noexcept { return ticks_commanded_; }
  std::uint64_t ticks_held() const noexcept { return ticks_held_; }
  std::uint64_t hold_entries() const noexcept { return hold_entries_; }
  const std::array<DeviceHold, kMaxHolds>& holds() const noexcept { return holds_; }
  std::uint64_t overruns() const noexcept { return overruns_; }
  std::uint64_t publish_failures() const noexcept { return publish_failures_; }
  std::uint64_t state_publishes() const noexcept { return state_publishes_; }
  bool diverged() const noexcept { return diverged_; }
  bool interrupted() const noexcept { return interrupted_; }

 private:
  void measure_and_publish(long k, double t) noexcept;  // measured_js, measured_cf
  void take_commands(std::int64_t now_ns) noexcept;     // the check; the newest accepted
  void apply(double t, std::int64_t now_ns) noexcept;   // the command, or the hold
  void enter_hold(double t) noexcept;
  void publish_operating_state(long k, bool force) noexcept;
  void log_row(double t, std::int64_t now_ns, double late_us) noexcept;

  DeviceParts& p_;
  const std::atomic<bool>& stop_;
  const TimeOrigin origin_;
  const double h_;
  const std::int64_t h_ns_, spin_ns_, timeout_ns_;
  const long last_k_;       // K = round(duration / h)
  const long state_every_;  // ticks between operating_state samples (10 Hz)

  long k_, ticks_run_ = 0;
  sim::StateSample own_;
  Eigen::VectorXd effort_;  // the newest accepted command
  transport::DeviceJoints tx_, rx_;
  transport::DeviceWrench wrench_;
  transport::DeviceOperatingState op_state_;
  transport::DeviceState state_ = transport::DeviceState::kDisabled;
  bool have_command_ = false, new_command_ = false, holding_ = true;
  std::int64_t last_accept_ns_ = 0;  // CLOCK_REALTIME of the tick that took the newest command
  double last_command_t_ = 0.0, first_command_ = -1.0;
  std::uint64_t taken_ = 0, ticks_commanded_ = 0, ticks_held_ = 0, hold_entries_ = 0;
  std::array<DeviceHold, kMaxHolds> holds_{};
  std::uint64_t overruns_ = 0, publish_failures_ = 0, state_publishes_ = 0;
  bool diverged_ = false, interrupted_ = false;
};

}  // namespace teleop::runtime
