#pragma once

#include <nlohmann/json.hpp>
#include <string>

// `teleop report SWEEP_DIR` (docs/sweep.md, "Maps"): stability maps of a sweep directory
// drawn by gnuplot from a script left in the directory.
namespace teleop::tools {

inline constexpr const char* kSweepReportScriptName = "sweep_report.gp";

/// Whether dir holds a sweep (sweep.json and results.csv) rather than a `teleop sim` run.
bool is_sweep_directory(const std::string& dir);
/// The gnuplot script for the sweep described by sweep.json (`info`): with two or more axes
/// sweep_map.png (colour by verdict, Theorem 1 and the exact boundary over it) and
/// sweep_map_rms.png (colour by the rms tracking error), with one axis sweep_lines.png.
/// The figures' file names are appended to `figures`.
std::string sweep_gnuplot_script(const nlohmann::json& info, std::vector<std::string>& figures);
/// Writes the script, runs gnuplot in dir, checks the figures; returns kExitOk. Throws
/// InputError (exit 2) for an unreadable sweep.json, RunError (exit 1) when gnuplot fails.
int run_sweep_report(const std::string& dir, const std::string& gnuplot);

}  // namespace teleop::tools
