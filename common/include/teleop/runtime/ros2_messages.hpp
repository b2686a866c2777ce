#pragma once

// The wire types as ROS 2 messages (docs/recording.md, "Schemas"): the definitions of
// msg/teleop_msgs/*.msg (embedded at build time) and the CDR encoding of each type, the bytes
// a ROS 2 node on Fast DDS would have sent for the same message.

#include <cstddef>
#include <cstdint>

#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

struct Ros2Type {
  const char* name;        // "teleop_msgs/msg/StateSample": the MCAP schema name
  const char* definition;  // the .msg text: the schema data (encoding "ros2msg")
};
extern const Ros2Type kStateSampleType;
extern const Ros2Type kChannelStatsType;
extern const Ros2Type kProcessStatusType;

/// Room for the largest encoded message (a StateSample with 32 joints and 6 forces is 1180
/// bytes).
inline constexpr std::size_t kMaxCdrBytes = 1184;

/// CDR (encapsulation header included) into buf; returns the size, 0 if it did not fit.
/// Allocation-free: they run on the transport's receive threads.
std::size_t encode_cdr(const transport::WireState& s, std::uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode_cdr(const transport::StatusReport& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;
std::size_t encode_cdr(const transport::ChannelStatsReport& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;

}  // namespace teleop::runtime
