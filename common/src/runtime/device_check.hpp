#pragma once

// The checks every sample crossing the device boundary passes before it is used
// (docs/devices.md, "Safety"): the endpoint checks the measured states it takes, the device
// checks the effort commands. A rejected sample is never applied; it is counted by reason.
// Allocation-free and clock-free (the caller passes its receive time): runs in the tick.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>

#include "teleop/transport/device_link.hpp"

namespace teleop::runtime {

enum class DeviceReject : std::uint8_t {
  kSize = 0,      // n_position / n_velocity / n_effort not the model's number of joints
  kNames,         // joint names other than the model's (in its order)
  kNonFinite,     // a NaN or an infinity anywhere
  kRange,         // |q_i|, |q̇_i| or |effort_i| beyond the limits
  kSecondSender,  // another writer while the accepted one is live
  kStale,         // a stamp more than max_age from the receive time, or not newer than the last
  kCount
};
/// "size", "names", "non_finite", "out_of_range", "second_sender", "stale": the keys in the
/// summaries.
const char* device_reject_name(DeviceReject r) noexcept;

struct DeviceCheckLimits {
  int dof = 0;
  /// States carry position, velocity and effort (all dof long); commands effort only.
  bool is_state = true;
  double position_limit = 0.0;  // rad, |q_i| (states)
  double velocity_limit = 0.0;  // rad/s, |q̇_i| (states)
  /// |effort_i| beyond which a sample is implausible (N·m; +inf: any finite value). A
  /// command within it but beyond the actuator's limit is clipped by the device, not here.
  double effort_limit = 0.0;
  /// s between the stamp and the receive time, either way (the two clocks must agree within it).
  double max_age = 0.0;
  /// s after which a silent sender may be replaced by another (a restarted device/endpoint).
  double takeover_after = 0.0;
};

class DeviceSampleCheck {
 public:
  explicit DeviceSampleCheck(const DeviceCheckLimits& limits) noexcept : lim_(limits) {}

  /// Whether s may be used; a rejected sample is counted under its first failing reason.
  /// now_ns: the checker's CLOCK_REALTIME (the stamps are the sender's CLOCK_REALTIME).
  bool accept(const transport::DeviceJoints& s, std::int64_t now_ns) noexcept;

  std::uint64_t accepted() const noexcept { return accepted_; }
  std::uint64_t rejected(DeviceReject r) const noexcept {
    return counts_[static_cast<std::size_t>(r)];
  }
  std::uint64_t rejected_total() const noexcept;
  /// The stamp of the newest accepted sample (ns; 0 before the first).
  std::int64_t last_stamp() const noexcept { return last_stamp_; }
  const DeviceCheckLimits& limits() const noexcept { return lim_; }

 private:
  bool reject(DeviceReject r) noexcept {
    ++counts_[static_cast<std::size_t>(r)];
    return false;
  }
  bool values_ok(const transport::DeviceJoints& s, bool& finite) const noexcept;

  DeviceCheckLimits lim_;
  std::array<std::uint64_t, static_cast<std::size_t>(DeviceReject::kCount)> counts_{};
  std::uint64_t accepted_ = 0;
  std::uint64_t writer_ = 0;     // the accepted sender (0: none yet)
  std::int64_t last_stamp_ = 0;  // of the newest accepted sample
  std::int64_t last_heard_ = 0;  // receive time of the newest accepted sample
};

/// What a summary says of a check and the link in front of it (<role>.json, <side>-device.json):
/// {"total", one count per DeviceReject reason, "mailbox_overflow", "malformed"}.
nlohmann::json rejections_json(const DeviceSampleCheck& check, std::uint64_t mailbox_overflow,
                               std::uint64_t malformed);

}  // namespace teleop::runtime
