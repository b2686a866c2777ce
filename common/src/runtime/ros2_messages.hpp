#pragma once

// The wire types as ROS 2 messages (docs/recording.md, "Schemas"): the definitions of
// msg/teleop_msgs/*.msg (embedded at build time) and the CDR encoding of each type, the bytes
// a ROS 2 node on Fast DDS would have sent for the same message.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

struct Ros2Type {
  const char* name;        // "teleop_msgs/msg/StateSample": the MCAP schema name
  const char* definition;  // the .msg text: the schema data (encoding "ros2msg")
};
extern const Ros2Type kStateSampleType;
extern const Ros2Type kChannelStatsType;
extern const Ros2Type kProcessStatusType;
// The device boundary's types (msg/sensor_msgs, msg/geometry_msgs, msg/crtk_msgs): the .msg
// text followed by each type it uses, as ROS 2's recorders concatenate them (a line of 80
// '=', "MSG: pkg/Type", its definition).
extern const Ros2Type kJointStateType;
extern const Ros2Type kWrenchStampedType;
extern const Ros2Type kOperatingStateType;

/// Room for the largest encoded message: a JointState with 32 joint names and a frame_id of
/// kMaxNameBytes (63) each and 32 entries in each array is 3052 bytes (a StateSample with 32
/// joints and 6 forces 1180).
inline constexpr std::size_t kMaxCdrBytes = 3056;

/// CDR (encapsulation header included) into buf; returns the size, 0 if it did not fit.
/// Allocation-free: they run on the transport's receive threads.
std::size_t encode_cdr(const transport::WireState& s, std::uint8_t* buf, std::size_t cap) noexcept;
std::size_t encode_cdr(const transport::StatusReport& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;
std::size_t encode_cdr(const transport::ChannelStatsReport& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;
/// The boundary's messages as the DeviceBus delivered them: header.stamp from stamp_ns, the
/// received frame_id and joint names (DeviceJoints::name, DeviceWrench::frame_id), the
/// values; OperatingState's frame_id empty.
std::size_t encode_cdr(const transport::DeviceJoints& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;
std::size_t encode_cdr(const transport::DeviceWrench& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;
std::size_t encode_cdr(const transport::DeviceOperatingState& s, std::uint8_t* buf,
                       std::size_t cap) noexcept;

/// One device-boundary topic of a deployment (docs/devices.md, "Topics"), as `teleop record`
/// and `teleop view` carry it: the ROS 2 name is the MCAP / Foxglove topic.
struct BoundaryTopic {
  enum class Kind : std::uint8_t { kJoints, kWrench, kOperatingState };
  std::string topic;      // "/teleop/pair0/leader/measured_js"
  std::string dds_topic;  // "rt/teleop/pair0/leader/measured_js"
  Kind kind = Kind::kJoints;
  transport::DeviceQos qos = transport::DeviceQos::kSensorData;  // the writer's (and ours)
  const Ros2Type* type = nullptr;
};

/// Each pair's boundary topics under the ROS 2 namespace `ros_namespace`: per side (leader,
/// then follower) measured_js, (follower) measured_cf, servo_jf, operating_state and
/// joint_states.
std::vector<BoundaryTopic> boundary_topics(const std::vector<std::uint32_t>& pairs,
                                           const std::string& ros_namespace);

/// A read-only subscription to one boundary topic: on_sample(sample, log_time, publish_time)
/// with the sample as delivered (DeviceJoints, DeviceWrench or DeviceOperatingState), log_time
/// the receive time and publish_time its header.stamp (CLOCK_REALTIME ns). Throws what the
/// DeviceBus throws (e.g. DDS Security refusing the reader).
template <class OnSample>
std::unique_ptr<transport::Subscription> subscribe_boundary(transport::DeviceBus& bus,
                                                            const BoundaryTopic& t,
                                                            OnSample on_sample);

std::int64_t ros2_realtime_ns() noexcept;  // CLOCK_REALTIME now, ns

template <class OnSample>
std::unique_ptr<transport::Subscription> subscribe_boundary(transport::DeviceBus& bus,
                                                            const BoundaryTopic& t,
                                                            OnSample on_sample) {
  using Kind = BoundaryTopic::Kind;
  switch (t.kind) {
    case Kind::kJoints:
      return bus.joints_reader(t.dds_topic, {}, t.qos,
                               [on_sample](const transport::DeviceJoints& s) {
                                 on_sample(s, s.t_receive_ns, s.stamp_ns);
                               });
    case Kind::kWrench:
      return bus.wrench_reader(t.dds_topic, [on_sample](const transport::DeviceWrench& s) {
        on_sample(s, s.t_receive_ns, s.stamp_ns);
      });
    case Kind::kOperatingState:
      break;
  }
  // The operating state carries no receive time: the handler's clock, on the receive thread.
  return bus.operating_state_reader(t.dds_topic,
                                    [on_sample](const transport::DeviceOperatingState& s) {
                                      on_sample(s, ros2_realtime_ns(), s.stamp_ns);
                                    });
}

}  // namespace teleop::runtime
