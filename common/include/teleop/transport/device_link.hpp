#pragma once

// The device boundary (docs/devices.md): the topics between an endpoint (teleop-leader,
// teleop-follower with `--device external`) and its device (teleop-device, or a real
// driver), in ROS 2's wire format: DDS topics "rt/<namespace>/pair<N>/<side>/<leaf>", types
// sensor_msgs/msg/JointState, geometry_msgs/msg/WrenchStamped, crtk_msgs/msg/OperatingState
// (on the wire sensor_msgs::msg::dds_::JointState_ and so on), no DDS partitions. No DDS
// header here: the implementations sit behind the Bus (transport.hpp).

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "teleop/transport/transport.hpp"

namespace teleop::transport {

/// The leaves of one side's boundary (CRTK names, docs/devices.md "Topics").
inline constexpr const char* kMeasuredJs = "measured_js";  // device → endpoint, JointState
inline constexpr const char* kMeasuredCf =
    "measured_cf";                                   // follower device → endpoint, WrenchStamped
inline constexpr const char* kServoJf = "servo_jf";  // endpoint → device, JointState (effort)
inline constexpr const char* kOperatingState = "operating_state";  // device → anyone
inline constexpr const char* kJointStates = "joint_states";  // endpoint → ROS 2 tools, JointState

/// The ROS 2 name of one side's boundary topic: "<ns>/pair<pair>/<side>/<leaf>", ns a ROS 2
/// namespace ("/teleop"; "" or "/" = none), side "leader" or "follower".
std::string device_topic(const std::string& ns, std::uint32_t pair, const std::string& side,
                         const char* leaf);
/// The DDS topic of a ROS 2 topic name (ROS 2 design, "Topic and Service name mapping to
/// DDS"): "rt" + name ("/teleop/pair0/leader/measured_js" → "rt/teleop/pair0/leader/measured_js").
std::string ros_to_dds_topic(const std::string& ros_name);

/// The longest joint name or frame_id the boundary carries, in bytes (docs/devices.md,
/// "Types"): a writer or reader made with a longer one throws DdsError, a received sample
/// with a longer one is dropped and counted (Subscription::malformed()), as one with more
/// than kMaxJoints entries in an array.
inline constexpr std::size_t kMaxNameBytes = 63;
/// A name as received: its bytes and a NUL (at most kMaxNameBytes before the NUL).
using DeviceName = std::array<char, kMaxNameBytes + 1>;
/// Copies s into out, NUL-terminated; false (out unchanged) when s is longer than
/// kMaxNameBytes.
bool set_device_name(DeviceName& out, std::string_view s) noexcept;
/// The bytes of n before its NUL.
std::string_view device_name(const DeviceName& n) noexcept;
/// Set-up: throws DdsError naming the topic for a name longer than kMaxNameBytes (a joint
/// name, or the frame_id when frame is true).
void check_device_name(const std::string& s, const std::string& dds_topic, bool frame = false);
void check_device_names(const std::vector<std::string>& names, const std::string& dds_topic);

/// sensor_msgs/msg/JointState with fixed arrays, so that filling and reading it never
/// allocates. Measured state: position, velocity and effort (the torque applied) of n joints;
/// an effort command: effort only (n_position = n_velocity = 0). The names travel on the
/// wire (the model's joint names, set when the writer is made: a writer ignores n_name and
/// name) and are checked by the transport on reception (names_match).
struct DeviceJoints {
  std::int64_t stamp_ns = 0;  // header.stamp as CLOCK_REALTIME ns. A command echoes the
                              // stamp of the measured state it was computed from.
  int n_position = 0, n_velocity = 0, n_effort = 0;  // entries sent (0..kMaxJoints each)
  std::array<double, kMaxJoints> position{};         // rad
  std::array<double, kMaxJoints> velocity{};         // rad/s
  std::array<double, kMaxJoints> effort{};           // N·m
  // Filled by the transport on reception, as on the wire: the names the sample carried and
  // its header.frame_id (teleop's writers send it empty).
  int n_name = 0;
  std::array<DeviceName, kMaxJoints> name{};
  DeviceName frame_id{};
  // Not on the wire, filled by the transport on reception:
  std::int64_t t_receive_ns = 0;  // the receiver's CLOCK_REALTIME at delivery
  std::uint64_t writer = 0;       // the sender's identity (the DDS publication handle), != 0
  bool names_match = true;  // the names were the reader's joint names in order, or none at all
};

/// Reception: s.name and s.n_name from the n names of a sample, name_at(i) giving the i-th
/// as a std::string_view; false (a malformed sample) for more than kMaxJoints names or one
/// longer than kMaxNameBytes. Allocation-free.
template <class NameAt>
bool set_joint_names(DeviceJoints& s, std::size_t n, NameAt name_at) noexcept {
  if (n > static_cast<std::size_t>(kMaxJoints)) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (!set_device_name(s.name[i], name_at(i))) return false;
  s.n_name = static_cast<int>(n);
  return true;
}

/// geometry_msgs/msg/WrenchStamped (base frame of the follower's model; frame_id set when
/// the writer is made): the measured contact wrench at the tool.
struct DeviceWrench {
  std::int64_t stamp_ns = 0;       // header.stamp, CLOCK_REALTIME ns
  std::array<double, 3> force{};   // N
  std::array<double, 3> torque{};  // N·m
  DeviceName frame_id{};           // filled on reception (a writer sends the one it was made with)
  std::int64_t t_receive_ns = 0;   // not on the wire
  std::uint64_t writer = 0;        // not on the wire
};

/// crtk_msgs/msg/OperatingState (CRTK): state "ENABLED", "DISABLED", "PAUSED", "FAULT".
enum class DeviceState : std::uint8_t { kDisabled = 0, kEnabled = 1, kPaused = 2, kFault = 3 };
/// "DISABLED", "ENABLED", "PAUSED", "FAULT": the CRTK spellings on the wire.
const char* device_state_name(DeviceState s) noexcept;
/// The DeviceState of a CRTK spelling; false (out unchanged) for any other string.
bool device_state_from_name(const char* name, DeviceState& out) noexcept;
struct DeviceOperatingState {
  std::int64_t stamp_ns = 0;
  DeviceState state = DeviceState::kDisabled;
  bool is_homed = false;
  bool is_busy = false;
};

using JointsHandler = std::function<void(const DeviceJoints&)>;
using WrenchHandler = std::function<void(const DeviceWrench&)>;
using OperatingStateHandler = std::function<void(const DeviceOperatingState&)>;

/// Writers of the boundary types. publish() never blocks, never throws and allocates nothing
/// (the names and frame_id were set when the writer was made); false if the middleware
/// refused the sample.
class JointsWriter {
 public:
  virtual ~JointsWriter() = default;
  virtual bool publish(const DeviceJoints& s) noexcept = 0;
  virtual int matched() const = 0;
};
class WrenchWriter {
 public:
  virtual ~WrenchWriter() = default;
  virtual bool publish(const DeviceWrench& s) noexcept = 0;
  virtual int matched() const = 0;
};
class OperatingStateWriter {
 public:
  virtual ~OperatingStateWriter() = default;
  virtual bool publish(const DeviceOperatingState& s) noexcept = 0;
};

/// The QoS of a boundary topic (docs/devices.md, "QoS"): the 1 kHz topics (measured_js,
/// measured_cf, servo_jf) as ROS 2's sensor-data profile (best effort, volatile, KEEP_LAST
/// 5, as rmw_qos_profile_sensor_data); joint_states as ROS 2's default (reliable, volatile,
/// KEEP_LAST 10); operating_state reliable and transient-local (KEEP_LAST 1), so a late joiner
/// learns the device's state.
enum class DeviceQos : std::uint8_t { kSensorData, kDefault, kLatched };

/// The factory of the boundary's readers and writers on one participant, for the topics
/// named as DDS topics (ros_to_dds_topic). Set-up calls throw DdsError; the entities must
/// not outlive the bus. The Cyclone DDS and Fast DDS buses implement it with the types
/// generated from msg/ (docs/devices.md, "Types").
class DeviceBus {
 public:
  virtual ~DeviceBus() = default;
  virtual std::unique_ptr<JointsWriter> joints_writer(const std::string& dds_topic,
                                                      const std::vector<std::string>& names,
                                                      DeviceQos qos) = 0;
  /// names: the joint names a sample must carry (in this order) or leave empty; a sample
  /// with other names is delivered with names_match = false, and every sample with the names
  /// and frame_id it carried. A sample with more than kMaxJoints entries in an array, or a
  /// name or frame_id over kMaxNameBytes, is dropped and counted (Subscription::malformed()).
  /// The writers' and readers' names (and the wrench's frame_id) are held to kMaxNameBytes
  /// when they are made (DdsError).
  virtual std::unique_ptr<Subscription> joints_reader(const std::string& dds_topic,
                                                      const std::vector<std::string>& names,
                                                      DeviceQos qos, JointsHandler on_sample) = 0;
  virtual std::unique_ptr<WrenchWriter> wrench_writer(const std::string& dds_topic,
                                                      const std::string& frame_id) = 0;
  virtual std::unique_ptr<Subscription> wrench_reader(const std::string& dds_topic,
                                                      WrenchHandler on_sample) = 0;
  virtual std::unique_ptr<OperatingStateWriter> operating_state_writer(
      const std::string& dds_topic) = 0;
  virtual std::unique_ptr<Subscription> operating_state_reader(const std::string& dds_topic,
                                                               OperatingStateHandler h) = 0;
};

/// The boundary bus of a transport bus (the same participant): the Cyclone DDS and Fast DDS
/// buses have one; throws DdsError for a bus without (e.g. a test's in-memory bus that does
/// not model the boundary).
DeviceBus& device_bus(Bus& bus);

/// The endpoint's end of one side's boundary: takes the measured state (and, at the
/// follower, the wrench) from lock-free mailboxes the receive threads fill, sends effort
/// commands. take_*() and send_command() never block, allocate or throw: they run in the tick.
class DeviceClientLink {
 public:
  virtual ~DeviceClientLink() = default;
  /// The oldest measured state not yet taken; false when none is waiting.
  virtual bool take_state(DeviceJoints& out) noexcept = 0;
  /// The oldest wrench not yet taken; false when none is waiting (always at the leader).
  virtual bool take_wrench(DeviceWrench& out) noexcept = 0;
  /// One effort command (n_effort = dof). False if the middleware refused it.
  virtual bool send_command(const DeviceJoints& cmd) noexcept = 0;
  /// Until a device's state writer matched (and the command reader), or timeout. Set-up only.
  virtual bool wait_matched(std::chrono::milliseconds timeout) = 0;
  virtual std::uint64_t overflowed() const noexcept = 0;  // mailbox full: samples lost
  virtual std::uint64_t malformed() const noexcept = 0;   // the transport's drops
};

/// The device's end (teleop-device, or what a driver does): publishes the measured state,
/// the wrench and the operating state; takes the effort commands.
class DeviceServerLink {
 public:
  virtual ~DeviceServerLink() = default;
  virtual bool publish_state(const DeviceJoints& s) noexcept = 0;
  virtual bool publish_wrench(const DeviceWrench& w) noexcept = 0;  // follower only
  virtual bool publish_operating_state(const DeviceOperatingState& s) noexcept = 0;
  /// The oldest command not yet taken; false when none is waiting.
  virtual bool take_command(DeviceJoints& out) noexcept = 0;
  /// Until an endpoint's command writer matched (and the state reader), or timeout.
  virtual bool wait_matched(std::chrono::milliseconds timeout) = 0;
  virtual std::uint64_t overflowed() const noexcept = 0;
  virtual std::uint64_t malformed() const noexcept = 0;
};

/// Where one side's boundary lives: the ROS 2 namespace, the pair, the side, the model's
/// joint names, the base frame (the wrench's frame_id) and the mailbox depth.
struct DeviceEndpoint {
  std::string ros_namespace = "/teleop";
  std::uint32_t pair = 0;
  std::string side;  // "leader" | "follower"
  std::vector<std::string> joint_names;
  std::string base_frame = "base";
  int depth = 8;
};

/// The links over any bus with a DeviceBus (device_bus(*bus)); they keep the bus alive.
std::unique_ptr<DeviceClientLink> make_device_client_link(std::shared_ptr<Bus> bus,
                                                          const DeviceEndpoint& where);
std::unique_ptr<DeviceServerLink> make_device_server_link(std::shared_ptr<Bus> bus,
                                                          const DeviceEndpoint& where);

}  // namespace teleop::transport
