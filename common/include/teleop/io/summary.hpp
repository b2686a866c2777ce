#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/sim/simulation.hpp"

namespace teleop::io {

nlohmann::json metrics_json(const sim::Metrics& m);
nlohmann::json stability_json(const sim::ChannelStability& c);

/// The summary.json of `teleop sim` (and of `teleop run`):
/// {"scenario", "duration", "controllers": {NAME: {metrics…, "wall_time_s"}},
///  "stability": {NAME: {"forward"|"backward": {"bound","d_max","ddot_max","satisfied"}}}}
nlohmann::json summary_json(const config::Scenario& s,
                            const std::vector<sim::SimulationResult>& results);

/// Writes JSON with 2-space indentation; throws std::runtime_error on failure.
void write_json(const std::string& path, const nlohmann::json& j);

}  // namespace teleop::io
