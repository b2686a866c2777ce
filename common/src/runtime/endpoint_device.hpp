#pragma once

// The endpoint's side of the device boundary (docs/devices.md, "Safety"): where its topics
// are, the check of the measured states, and the mode machine that treats a device without
// fresh valid state as the receive-side protocol treats a lost peer (safe-hold, then the
// ramped re-arm once valid state flows again). Sized at construction; update() never
// allocates, locks or throws: it runs in the tick.

#include <cstdint>

#include "teleop/config/scenario.hpp"
#include "teleop/runtime/device_check.hpp"
#include "teleop/transport/device_link.hpp"

namespace teleop::runtime {

/// One side's boundary for the scenario: device.namespace, the pair, the side, the model's
/// joint names (a URDF arm's moving joints, base to tool; joint1…jointN for the planar
/// arms) and its base frame (the URDF's base link, "base" for the planar arms).
transport::DeviceEndpoint device_boundary(const config::Scenario& s, control::Role role,
                                          std::uint32_t pair);

/// The check of the measured states at the endpoint: the model's dof, the runtime's joint and
/// velocity limits, any finite effort (the measured effort is reported, never used), max_age
/// device.state_timeout, a silent device replaceable after kDeviceTakeoverTimeouts of them.
DeviceCheckLimits device_state_limits(const config::Scenario& s);
inline constexpr double kDeviceTakeoverTimeouts = 4.0;

/// Whether the device's state is usable, tick by tick:
///   starting → valid  the first tick with a fresh state (until then the plant is at its
///                     configured start, as the batch simulator's, and no command is sent);
///   starting → hold   none by state_timeout after run time 0;
///   valid    → hold   a tick without a fresh state (none newer than state_timeout);
///   hold     → valid  fresh states at every tick for rearm_time; the coupling then ramps
///                     from 0 to 1 over rearm_ramp (a tick without one in the ramp: hold).
class DeviceGuard {
 public:
  enum class Mode : std::uint8_t { kStarting, kValid, kHold };
  struct Step {
    bool entered_hold = false;
    bool rearm_started = false;
  };
  DeviceGuard(double state_timeout, double rearm_time, double rearm_ramp) noexcept
      : state_timeout_(state_timeout), rearm_time_(rearm_time), rearm_ramp_(rearm_ramp) {}

  /// At the tick of run time t: fresh = a valid state no older than state_timeout is there.
  Step update(bool fresh, double t) noexcept;

  Mode mode() const noexcept { return mode_; }
  bool holding() const noexcept { return mode_ == Mode::kHold; }
  /// 1 while starting and valid after the ramp, 0 in hold, in between while ramping.
  double coupling() const noexcept { return coupling_; }
  bool lost() const noexcept { return lost_; }                 // no fresh state at the last update
  std::uint64_t entries() const noexcept { return entries_; }  // hold entries
  std::uint64_t missing_ticks() const noexcept { return missing_; }  // ticks without one
  double last_fresh() const noexcept { return last_fresh_t_; }       // run time, -1 before any
  double held_since() const noexcept { return held_since_; }         // run time of the last entry

 private:
  void enter_hold(double t, Step& step) noexcept;

  double state_timeout_, rearm_time_, rearm_ramp_;
  Mode mode_ = Mode::kStarting;
  double coupling_ = 1.0, ramp_start_ = -1.0, flowing_since_ = -1.0;
  double last_fresh_t_ = -1.0, held_since_ = -1.0;
  bool lost_ = false;
  std::uint64_t entries_ = 0, missing_ = 0;
};

const char* device_guard_mode_name(DeviceGuard::Mode m) noexcept;  // "starting", "valid", "hold"

}  // namespace teleop::runtime
