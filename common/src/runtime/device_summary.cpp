#include "device_summary.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "run_summary.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/transport/device_link.hpp"

namespace teleop::runtime {
namespace {

// What the check and the transport did with the commands (docs/devices.md, "Safety").
nlohmann::json commands_json(const DeviceParts& parts, const DeviceLoop& loop) {
  const DeviceSampleCheck& check = parts.check;
  const nlohmann::json rej =
      rejections_json(check, parts.link->overflowed(), parts.link->malformed());
  return {{"taken", loop.commands_taken()},
          {"accepted", check.accepted()},
          {"rejected", rej},
          {"effort_plausible", check.limits().effort_limit},
          {"latency_us", percentiles_us(parts.command_latency, false)}};
}

// When the device held: before the first command (DISABLED) and every hold after one.
nlohmann::json hold_json(const DeviceLoop& loop, const config::Scenario& s, double damping) {
  nlohmann::json holds = nlohmann::json::array();
  const std::uint64_t kept = std::min<std::uint64_t>(loop.hold_entries(), DeviceLoop::kMaxHolds);
  for (std::uint64_t i = 0; i < kept; ++i) {
    const DeviceHold& h = loop.holds()[i];
    holds.push_back({{"from_s", h.from},
                     {"last_command_s", h.last_command},
                     {"to_s", h.to < 0 ? nlohmann::json(nullptr) : nlohmann::json(h.to)}});
  }
  const double h = s.control_period;
  const double first = loop.first_command();
  const double waited = first < 0 ? static_cast<double>(loop.ticks_held()) * h
                                  : first - static_cast<double>(loop.origin().first_tick) * h;
  return {{"command_timeout_s", s.device.command_timeout},
          {"damping", damping},
          {"first_command_s", first < 0 ? nlohmann::json(nullptr) : nlohmann::json(first)},
          {"before_first_command_s", waited},
          {"entries", loop.hold_entries()},
          {"held_s", static_cast<double>(loop.ticks_held()) * h - waited},
          {"commanded_s", static_cast<double>(loop.ticks_commanded()) * h},
          {"episodes", holds}};
}

// <role>-device.json (docs/devices.md, "teleop-device").
nlohmann::json summary_json(const DeviceParts& parts, const DeviceLoop& loop,
                            const config::Scenario& s, const DeviceRunOptions& o,
                            const RealtimeStatus& rt) {
  nlohmann::json j = loop_summary_json(parts, loop, o, rt, false);
  j["program"] = parts.program;
  j["topics"] = {{"state", parts.state_topic}, {"command", parts.command_topic}};
  j["commands"] = commands_json(parts, loop);
  j["hold"] = hold_json(loop, s, parts.hold_damping);
  // The ticks an effort was clipped to the actuators' limits (docs/models.md §7).
  j["saturation"] = io::saturation_json(parts.plant->saturation(), false);
  j["operating_state"] = {{"at_end", transport::device_state_name(loop.state())},
                          {"samples", loop.state_publishes()}};
  j["log"] = {{"file", std::string(parts.role_name) + "-device.csv"},
              {"rows", parts.log->rows_written()},
              {"dropped_rows", parts.log->rows_dropped()}};
  return j;
}

void print_done(const DeviceParts& parts, const DeviceLoop& loop) {
  std::fprintf(stderr,
               "%s: %s %s after %ld ticks; jitter p99 %.1f us, commands accepted %llu, "
               "rejected %llu, holds %llu, latency p99 %.1f us; wrote %s and %s\n",
               parts.program.c_str(), parts.role_name, loop.interrupted() ? "stopped" : "done",
               loop.ticks_run(), parts.wake_late.percentile_us(0.99),
               static_cast<unsigned long long>(parts.check.accepted()),
               static_cast<unsigned long long>(parts.check.rejected_total()),
               static_cast<unsigned long long>(loop.hold_entries()),
               parts.command_latency.percentile_us(0.99), parts.csv_path.c_str(),
               parts.json_path.c_str());
}

}  // namespace

void write_device_summary(const DeviceParts& parts, const DeviceLoop& loop,
                          const config::Scenario& s, const DeviceRunOptions& o,
                          const RealtimeStatus& rt, bool log_ok) {
  RunFaults faults;
  if (!log_ok) faults.add() << parts.log->error();
  if (!write_json_file(parts.json_path, summary_json(parts, loop, s, o, rt)))
    faults.add() << "cannot write " << parts.json_path;
  if (loop.diverged())
    faults.add() << "the " << parts.role_name << "'s plant diverged at t = " << loop.run_time()
                 << " s";
  if (loop.first_command() < 0 && !loop.interrupted())
    faults.add() << "no valid command on " << parts.command_topic << " in the whole run ("
                 << parts.check.rejected_total() << " rejected); the device held throughout";
  if (!o.quiet) print_done(parts, loop);
  faults.throw_if_any();
}

}  // namespace teleop::runtime
