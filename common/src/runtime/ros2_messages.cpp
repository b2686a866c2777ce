#include "teleop/runtime/ros2_messages.hpp"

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

}  // namespace teleop::runtime
