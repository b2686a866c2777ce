#include "teleop/runtime/ros2_messages.hpp"

#include <time.h>

#include <algorithm>

#include "teleop/mcap/cdr_writer.hpp"
#include "teleop/mcap/mcap_run_logs.hpp"

namespace teleop::runtime {

static_assert(mcap::kStateWireVersion == transport::kWireVersion,
              "the recordings' StateSample decoder (mcap_run_logs) reads another layout");

// Field order and types as in msg/teleop_msgs/*.msg (which mirror idl/teleop.idl).

std::size_t encode_cdr(const transport::WireState& s, std::uint8_t* buf, std::size_t cap) noexcept {
  mcap::CdrWriter w(buf, cap);
  w.u32(s.pair);
  w.u16(s.wire_version);
  w.u8(s.role);
  w.u64(s.session);
  w.i64(s.seq);
  w.i64(s.t_send_ns);
  w.i64(s.echo_seq);
  w.i64(s.echo_t_send_ns);
  w.i64(s.echo_hold_ns);
  w.u8(s.mode);
  const auto nj = static_cast<std::size_t>(std::clamp(s.n_joints, 0, transport::kMaxJoints));
  const auto nf = static_cast<std::size_t>(std::clamp(s.n_force, 0, transport::kMaxForce));
  w.f64_sequence(s.q.data(), nj);
  w.f64_sequence(s.qd.data(), nj);
  w.f64_sequence(s.tau.data(), nj);
  w.f64_sequence(s.force.data(), nf);
  w.f64_sequence(s.wave.data(), nj);
  w.f64(s.energy);
  return w.size();
}

std::size_t encode_cdr(const transport::StatusReport& s, std::uint8_t* buf,
                       std::size_t cap) noexcept {
  mcap::CdrWriter w(buf, cap);
  // string<=16: a longer role (not sent by teleop's programs) is cut to the bound.
  w.string(std::string_view(s.role).substr(0, 16));
  w.u32(s.pair);
  w.u8(s.mode);
  for (double v : {s.run_time_s, s.coupling, s.measured_delay_s, s.tracking_error}) w.f64(v);
  for (std::uint64_t v :
       {s.ticks, s.overruns, s.rejected, s.samples_received, s.safe_hold_entries, s.lost})
    w.u64(v);
  w.u8(s.fault);
  return w.size();
}

std::size_t encode_cdr(const transport::ChannelStatsReport& s, std::uint8_t* buf,
                       std::size_t cap) noexcept {
  mcap::CdrWriter w(buf, cap);
  w.u32(s.pair);
  w.u8(s.direction);
  for (std::uint64_t v : {s.received, s.forwarded, s.dropped, s.duplicated, s.upstream_lost})
    w.u64(v);
  w.u32(s.queue_depth);
  for (double v :
       {s.applied_delay_s, s.release_error_p50_us, s.release_error_p99_us, s.release_error_max_us})
    w.f64(v);
  return w.size();
}

namespace {

// std_msgs/Header: builtin_interfaces/Time (sec rounded down, nanosec in [0, 1e9)) and the
// frame_id.
void header(mcap::CdrWriter& w, std::int64_t stamp_ns, std::string_view frame_id) noexcept {
  std::int64_t sec = stamp_ns / 1'000'000'000, rem = stamp_ns % 1'000'000'000;
  if (rem < 0) {
    rem += 1'000'000'000;
    --sec;
  }
  w.i32(static_cast<std::int32_t>(sec));
  w.u32(static_cast<std::uint32_t>(rem));
  w.string(frame_id);
}

std::size_t joints(int n) noexcept {
  return static_cast<std::size_t>(std::clamp(n, 0, transport::kMaxJoints));
}

}  // namespace

std::size_t encode_cdr(const transport::DeviceJoints& s, std::uint8_t* buf,
                       std::size_t cap) noexcept {
  mcap::CdrWriter w(buf, cap);
  header(w, s.stamp_ns, transport::device_name(s.frame_id));
  const std::size_t n_name = joints(s.n_name);
  w.u32(static_cast<std::uint32_t>(n_name));
  for (std::size_t i = 0; i < n_name; ++i) w.string(transport::device_name(s.name[i]));
  w.f64_sequence(s.position.data(), joints(s.n_position));
  w.f64_sequence(s.velocity.data(), joints(s.n_velocity));
  w.f64_sequence(s.effort.data(), joints(s.n_effort));
  return w.size();
}

std::size_t encode_cdr(const transport::DeviceWrench& s, std::uint8_t* buf,
                       std::size_t cap) noexcept {
  mcap::CdrWriter w(buf, cap);
  header(w, s.stamp_ns, transport::device_name(s.frame_id));
  for (const double v : s.force) w.f64(v);
  for (const double v : s.torque) w.f64(v);
  return w.size();
}

std::size_t encode_cdr(const transport::DeviceOperatingState& s, std::uint8_t* buf,
                       std::size_t cap) noexcept {
  mcap::CdrWriter w(buf, cap);
  header(w, s.stamp_ns, "");
  w.string(transport::device_state_name(s.state));
  w.u8(s.is_homed ? 1 : 0);
  w.u8(s.is_busy ? 1 : 0);
  return w.size();
}

std::vector<BoundaryTopic> boundary_topics(const std::vector<std::uint32_t>& pairs,
                                           const std::string& ros_namespace) {
  using Kind = BoundaryTopic::Kind;
  using transport::DeviceQos;
  struct Leaf {
    const char* name;
    Kind kind;
    DeviceQos qos;
    const Ros2Type* type;
    bool follower_only;
  };
  const Leaf leaves[] = {
      {transport::kMeasuredJs, Kind::kJoints, DeviceQos::kSensorData, &kJointStateType, false},
      {transport::kMeasuredCf, Kind::kWrench, DeviceQos::kSensorData, &kWrenchStampedType, true},
      {transport::kServoJf, Kind::kJoints, DeviceQos::kSensorData, &kJointStateType, false},
      {transport::kOperatingState, Kind::kOperatingState, DeviceQos::kLatched, &kOperatingStateType,
       false},
      {transport::kJointStates, Kind::kJoints, DeviceQos::kDefault, &kJointStateType, false}};
  std::vector<BoundaryTopic> v;
  for (const std::uint32_t pair : pairs)
    for (const std::string side : {"leader", "follower"})
      for (const Leaf& l : leaves) {
        if (l.follower_only && side != "follower") continue;
        BoundaryTopic t;
        t.topic = transport::device_topic(ros_namespace, pair, side, l.name);
        t.dds_topic = transport::ros_to_dds_topic(t.topic);
        t.kind = l.kind;
        t.qos = l.qos;
        t.type = l.type;
        v.push_back(std::move(t));
      }
  return v;
}

std::int64_t ros2_realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace teleop::runtime
