#include "teleop/runtime/device_check.hpp"

#include <cmath>
#include <cstdlib>

namespace teleop::runtime {

const char* device_reject_name(DeviceReject r) noexcept {
  switch (r) {
    case DeviceReject::kSize:
      return "size";
    case DeviceReject::kNames:
      return "names";
    case DeviceReject::kNonFinite:
      return "non_finite";
    case DeviceReject::kRange:
      return "out_of_range";
    case DeviceReject::kSecondSender:
      return "second_sender";
    case DeviceReject::kStale:
      return "stale";
    case DeviceReject::kCount:
      break;
  }
  return "?";
}

nlohmann::json rejections_json(const DeviceSampleCheck& check, std::uint64_t mailbox_overflow,
                               std::uint64_t malformed) {
  nlohmann::json rej{{"total", check.rejected_total()}};
  for (int r = 0; r < static_cast<int>(DeviceReject::kCount); ++r)
    rej[device_reject_name(static_cast<DeviceReject>(r))] =
        check.rejected(static_cast<DeviceReject>(r));
  rej["mailbox_overflow"] = mailbox_overflow;
  rej["malformed"] = malformed;
  return rej;
}

std::uint64_t DeviceSampleCheck::rejected_total() const noexcept {
  std::uint64_t n = 0;
  for (const std::uint64_t c : counts_) n += c;
  return n;
}

// Every value finite (finite = false otherwise) and within the limits.
bool DeviceSampleCheck::values_ok(const transport::DeviceJoints& s, bool& finite) const noexcept {
  finite = true;
  bool in_range = true;
  for (int i = 0; i < lim_.dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    const double e = s.effort[j];
    finite = finite && std::isfinite(e);
    in_range = in_range && std::fabs(e) <= lim_.effort_limit;
    if (!lim_.is_state) continue;
    const double q = s.position[j], qd = s.velocity[j];
    finite = finite && std::isfinite(q) && std::isfinite(qd);
    in_range =
        in_range && std::fabs(q) <= lim_.position_limit && std::fabs(qd) <= lim_.velocity_limit;
  }
  return finite && in_range;
}

bool DeviceSampleCheck::accept(const transport::DeviceJoints& s, std::int64_t now_ns) noexcept {
  const int n = lim_.dof;
  const bool sized = lim_.is_state ? s.n_position == n && s.n_velocity == n && s.n_effort == n
                                   : s.n_effort == n && s.n_position == 0 && s.n_velocity == 0;
  if (!sized) return reject(DeviceReject::kSize);
  if (!s.names_match) return reject(DeviceReject::kNames);
  bool finite = true;
  if (!values_ok(s, finite))
    return reject(finite ? DeviceReject::kRange : DeviceReject::kNonFinite);
  const auto takeover_ns = static_cast<std::int64_t>(lim_.takeover_after * 1e9);
  if (writer_ != 0 && s.writer != writer_ && now_ns - last_heard_ < takeover_ns)
    return reject(DeviceReject::kSecondSender);
  const bool same_writer = writer_ != 0 && s.writer == writer_;
  const auto max_age_ns = static_cast<std::int64_t>(lim_.max_age * 1e9);
  if (std::llabs(now_ns - s.stamp_ns) > max_age_ns || (same_writer && s.stamp_ns <= last_stamp_))
    return reject(DeviceReject::kStale);
  writer_ = s.writer;
  last_stamp_ = s.stamp_ns;
  last_heard_ = now_ns;
  ++accepted_;
  return true;
}

}  // namespace teleop::runtime
