#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/sim/simulation.hpp"

namespace teleop::io {

/// The metrics as summary.json has them: the rms tracking errors are null, with the
/// reason in "rms_unavailable", when the run ended before t_settle.
nlohmann::json metrics_json(const sim::Metrics& m);
/// An rms tracking error for a console table: "%.5f", or "n/a" before t_settle.
std::string rms_text(const sim::Metrics& m, double rms);
nlohmann::json stability_json(const control::ChannelStability& c);

/// One controller's entry of summary.json, however its metrics were obtained: from the
/// batch simulator (a SimulationResult) or from the logs of a distributed run.
struct ControllerSummary {
  std::string controller;  // the controller type's name (teleop/config/registry.hpp)
  sim::Metrics metrics;
  control::ChannelStability forward, backward;
  double wall_time_s = 0.0;  // s
  long ticks = 0;            // the last tick with a row (rows 0..ticks)
  bool interrupted = false;  // stopped before the scenario's end: "interrupted_at"
  bool diverged = false;     // the plant blew up: "diverged_at"
  std::optional<sim::CutMetrics> cut;  // the cutting task's metrics: "cut"
  /// The ticks each side's actuator limits acted: "saturation" (a distributed run: from the
  /// endpoints' <role>.json, absent if one lacks it).
  std::optional<sim::RunSaturation> saturation;
};
/// One side's saturation counts as the endpoints' <role>.json and summary.json have them:
/// {"torque_ticks", "force_ticks" (the leader only)} (docs/models.md §7).
nlohmann::json saturation_json(const sim::SaturationCounts& c, bool leader);
/// The "saturation" object of a controller's summary: {"leader": …, "follower": …}.
nlohmann::json saturation_json(const sim::RunSaturation& s);
/// The "cut" object of a controller's summary (docs/simulation.md §7).
nlohmann::json cut_json(const sim::CutMetrics& c);

/// The summary.json of `teleop sim` (and of `teleop run`):
/// {"scenario", "duration", "controllers": {NAME: {metrics…, "wall_time_s", "saturation"}},
///  "stability": {NAME: {"forward"|"backward": {"bound","d_max","ddot_max","satisfied"}}}}
nlohmann::json summary_json(const config::Scenario& s, const std::vector<ControllerSummary>& runs);
nlohmann::json summary_json(const config::Scenario& s,
                            const std::vector<sim::SimulationResult>& results);

/// Writes JSON with 2-space indentation; throws RunError (exit 1) on failure.
void write_json(const std::string& path, const nlohmann::json& j);

}  // namespace teleop::io
