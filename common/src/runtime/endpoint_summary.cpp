#include "endpoint_summary.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "run_summary.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

// Delays in seconds from a histogram in µs.
nlohmann::json delay_stats_s(const LatencyHistogram& h) {
  if (h.count() == 0) return nlohmann::json{{"count", 0}};
  return {{"p1", h.percentile(0.01) * 1e-6},
          {"p50", h.percentile(0.5) * 1e-6},
          {"p99", h.percentile(0.99) * 1e-6},
          {"max", h.max() * 1e-6},
          {"count", h.count()}};
}

// What the receive side saw: the protocol's counters by reason and the transport's drops
// before any check.
nlohmann::json receive_side_json(const PeerProtocol& protocol, const transport::StateLink& link) {
  nlohmann::json rej{{"total", protocol.rejected()}};
  for (int r = 0; r < static_cast<int>(RejectReason::kCount); ++r)
    rej[reject_reason_name(static_cast<RejectReason>(r))] =
        protocol.count(static_cast<RejectReason>(r));
  rej["mailbox_overflow"] = link.overflowed();
  // Dropped by the transport before any check (a sequence over its IDL bound, Fast DDS only).
  rej["over_bound"] = link.malformed();
  // Dropped by the transport for a key of another pair, or at its resource limits (issue 22).
  rej["foreign_key"] = link.foreign_keys();
  rej["resource_limits"] = link.over_limits();
  nlohmann::json holds = nlohmann::json::object();
  for (int r = 0; r < static_cast<int>(HoldReason::kCount); ++r)
    holds[hold_reason_name(static_cast<HoldReason>(r))] =
        protocol.holds(static_cast<HoldReason>(r));
  return {{"rejected", rej},
          {"accepted", protocol.accepted()},
          {"lost", protocol.lost()},
          {"safe_hold_entries", protocol.safe_hold_entries()},
          {"safe_hold", holds},
          {"sessions", protocol.sessions()},
          {"resyncs", protocol.resyncs()},
          {"duplicate_peer_episodes", protocol.duplicate_episodes()},
          {"peer_heard", protocol.peer_heard()},
          {"peer_stopped", protocol.peer_stopped()},
          {"samples_received", link.received()},
          {"mode_at_end", transport::wire_mode_name(protocol.mode())}};
}

// The device boundary (docs/devices.md): where the device was, what its states were, the
// commands sent; and this side's joint_states topic, or why it was not published.
nlohmann::json device_json(const EndpointParts& parts, const EndpointLoop& loop) {
  nlohmann::json j{{"mode", parts.external ? "external" : "internal"}};
  if (parts.external) {
    const DeviceSampleCheck& check = parts.device_check;
    const nlohmann::json rej =
        rejections_json(check, parts.device->overflowed(), parts.device->malformed());
    const DeviceGuard& guard = parts.device_guard;
    j.update({{"state_topic", parts.state_topic},
              {"states_accepted", check.accepted()},
              {"rejected", rej},
              {"lost_entries", guard.entries()},
              {"ticks_without_state", guard.missing_ticks()},
              {"last_valid_at_s", guard.last_fresh()},
              {"state_at_end", device_guard_mode_name(guard.mode())},
              {"commands_sent", loop.commands_sent()},
              {"command_failures", loop.command_failures()}});
  }
  nlohmann::json js{{"topic", parts.joint_states_topic}};
  if (parts.joint_states_every > 0) {
    js.update({{"every_ticks", parts.joint_states_every},
               {"published", loop.joint_states_sent()},
               {"failures", loop.joint_states_failures()}});
  } else {
    js["off"] = parts.joint_states_off;
  }
  j["joint_states"] = js;
  return j;
}

// A duplicate peer outlives its episode: it is the run's fault even if it ended.
const char* run_fault(const EndpointParts& parts, const EndpointLoop& loop) {
  return parts.protocol.duplicate_episodes() > 0 ? "duplicate_peer" : fault_name(loop.fault());
}

// <role>.json (docs/runtime.md, "Files").
nlohmann::json summary_json(const EndpointParts& parts, const EndpointLoop& loop,
                            const config::Scenario& s, const EndpointRunOptions& o,
                            const EndpointEnd& end) {
  nlohmann::json j = loop_summary_json(parts, loop, o, end.realtime, true);
  j["session"] = std::to_string(loop.session());  // a string: JSON numbers lose 64-bit ids
  j["controller"] = s.controller_type;
  j["clock_sync"] = s.runtime.clock_sync ? "synchronized" : "none";
  j["late_unpublished"] = loop.late_unpublished();  // ticks too late to be worth sending
  j["report_failures"] = end.report_failures;       // status reports it refused
  j.update(receive_side_json(parts.protocol, *parts.link));
  // A device without valid state holds the endpoint as a lost peer does: counted with them.
  j["safe_hold"]["device_lost"] = parts.device_guard.entries();
  j["safe_hold_entries"] = parts.protocol.safe_hold_entries() + parts.device_guard.entries();
  j["mode_at_end"] = transport::wire_mode_name(loop.mode());
  j["device"] = device_json(parts, loop);
  // The ticks this side's actuator limits acted (docs/models.md §7).
  j["saturation"] = io::saturation_json(parts.plant->saturation(), parts.role == Role::kLeader);
  j["fault"] = run_fault(parts, loop);
  // A law with a passivity observer (tdpa): its port's smallest observed energy and the
  // energy it sent (docs/runtime.md, "Files").
  if (std::isfinite(loop.observed_energy_min()))
    j["passivity"] = {{"observed_energy_min_j", loop.observed_energy_min()},
                      {"energy_sent_j", parts.plant->outputs().energy_tx}};
  j["measured_delay_s"] = {{"one_way", delay_stats_s(parts.remote.one_way)},
                           {"round_trip_half", delay_stats_s(parts.remote.rtt_half)}};
  j["log"] = {{"file", std::string(parts.role_name) + ".csv"},
              {"rows", parts.log->rows_written()},
              {"dropped_rows", parts.log->rows_dropped()}};
  return j;
}

// The faults that fail the run, in plain words, one a line.
void add_run_faults(const EndpointParts& parts, const EndpointLoop& loop, const config::Scenario& s,
                    const EndpointRunOptions& o, RunFaults& faults) {
  const char* remote = parts.role == Role::kLeader ? "follower" : "leader";
  if (loop.diverged()) faults.add() << "the plant diverged at t = " << loop.run_time() << " s";
  if (loop.fault() == kFaultNoPeer)
    faults.add() << "never heard from the " << remote << " (nothing on " << parts.in_topic
                 << " passed the checks); held since t = "
                 << parts.remote_profile->upper_bound() + s.runtime.watchdog_timeout << " s";
  if (loop.fault() == kFaultCredentialsExpired)
    faults.add() << "the " << remote << " was lost when the DDS Security credentials expired ("
                 << o.credentials_file << ", t = " << loop.expired_at()
                 << " s; last heard at t = " << loop.last_heard()
                 << " s): the plugins ended the matches; renew them (teleop pki renew) and start "
                    "again";
  if (parts.protocol.duplicate_episodes() > 0)
    faults.add() << "a second " << remote << " is publishing for pair " << o.pair << " ("
                 << parts.protocol.duplicate_episodes()
                 << " episode(s); held in safe-hold while both were alive)";
  // The device's state lost at the end (a run stopped by a signal may lose it first).
  if (loop.fault() == kFaultDeviceLost && !loop.interrupted())
    faults.add() << "the device's state on " << parts.state_topic
                 << " was not valid at the end (last valid at t = "
                 << parts.device_guard.last_fresh()
                 << " s; held since t = " << parts.device_guard.held_since() << " s; rejected "
                 << parts.device_check.rejected_total() << ", see \"device\" in " << parts.json_path
                 << ")";
}

void print_done(const EndpointParts& parts, const EndpointLoop& loop) {
  const PeerProtocol& protocol = parts.protocol;
  const std::uint64_t holds = protocol.safe_hold_entries() + parts.device_guard.entries();
  std::fprintf(stderr,
               "%s: %s after %ld ticks; jitter p99 %.1f us, overruns %llu, rejected %llu, "
               "lost %llu, safe-holds %llu; wrote %s and %s\n",
               parts.program.c_str(), loop.interrupted() ? "stopped" : "done", loop.ticks_run(),
               parts.wake_late.percentile(0.99), static_cast<unsigned long long>(loop.overruns()),
               static_cast<unsigned long long>(protocol.rejected()),
               static_cast<unsigned long long>(protocol.lost()),
               static_cast<unsigned long long>(holds), parts.csv_path.c_str(),
               parts.json_path.c_str());
}

}  // namespace

void write_endpoint_summary(const EndpointParts& parts, const EndpointLoop& loop,
                            const config::Scenario& s, const EndpointRunOptions& o,
                            const EndpointEnd& end) {
  RunFaults faults;
  if (!end.log_ok) faults.add() << parts.log->error();
  if (!write_json_file(parts.json_path, summary_json(parts, loop, s, o, end)))
    faults.add() << "cannot write " << parts.json_path;
  // Warnings: the run did not fail for them.
  if (parts.log->rows_dropped() > 0)
    std::cerr << parts.program << ": " << parts.log->rows_dropped()
              << " log rows dropped (writer too slow)\n";
  if (const auto n = parts.protocol.count(RejectReason::kWireVersion); n > 0)
    std::cerr << parts.program << ": refused " << n << " samples of another wire version (this "
              << "program " << transport::kWireVersion
              << "; docs/transport.md): build all programs from one tree\n";
  add_run_faults(parts, loop, s, o, faults);
  if (!o.quiet) print_done(parts, loop);
  faults.throw_if_any();
}

}  // namespace teleop::runtime
