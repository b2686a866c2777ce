#pragma once

// What the endpoints' and teleop-device's summaries share (docs/runtime.md, "Files";
// docs/devices.md, "teleop-device"): the histograms' statistics, the JSON file, and the faults
// that fail a run, thrown once after the summary is written. Private to the runtime layer.

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/latency_histogram.hpp"
#include "teleop/runtime/realtime.hpp"

namespace teleop::runtime {

/// A histogram in µs as {"p50", "p99", ["p999",] "max", "count"}.
nlohmann::json percentiles_us(const LatencyHistogram& h, bool p999);

/// The keys every loop's summary has (<role>.json, docs/runtime.md, "Files"; <role>-device.json,
/// docs/devices.md): who ran (role, transport, transport_config, security, pair), when and how
/// long (start_at_ns, first_tick, ticks, duration_s, interrupted, diverged), the timing
/// (period_jitter_us and tick_work_us, with p999 when asked; realtime; overruns) and
/// publish_failures. Parts and Loop: EndpointParts and EndpointLoop, or DeviceParts and DeviceLoop.
template <class Parts, class Loop>
nlohmann::json loop_summary_json(const Parts& parts, const Loop& loop, const LoopRunOptions& o,
                                 const RealtimeStatus& rt, bool p999);

/// Writes j to path, indented by 2, with a newline at the end; false if it could not.
bool write_json_file(const std::string& path, const nlohmann::json& j);

/// The faults of a run, in plain words, one a line, collected after the loop and thrown
/// together: run_main prints each line as "<program>: <line>" (util/error.hpp).
class RunFaults {
 public:
  /// The stream of a new fault line (no newline at its end).
  std::ostream& add();
  bool any() const noexcept { return count_ > 0; }
  /// RunError (exit 1) with every line, when there is one.
  void throw_if_any() const;

 private:
  std::ostringstream lines_;
  int count_ = 0;
};

nlohmann::json run_identity_json(const char* role_name, const LoopRunOptions& o);

template <class Parts, class Loop>
nlohmann::json loop_summary_json(const Parts& parts, const Loop& loop, const LoopRunOptions& o,
                                 const RealtimeStatus& rt, bool p999) {
  nlohmann::json j = run_identity_json(parts.role_name, o);
  j["start_at_ns"] = loop.origin().real_t0;
  j["first_tick"] = loop.origin().first_tick;
  j["ticks"] = loop.ticks_run();
  j["duration_s"] = loop.run_time();
  j["interrupted"] = loop.interrupted();
  j["diverged"] = loop.diverged();
  j["period_jitter_us"] = percentiles_us(parts.wake_late, p999);
  j["tick_work_us"] = percentiles_us(parts.tick_work, p999);
  j["realtime"] = realtime_json(rt);
  j["overruns"] = loop.overruns();
  j["publish_failures"] = loop.publish_failures();  // own samples the middleware refused
  return j;
}

}  // namespace teleop::runtime
