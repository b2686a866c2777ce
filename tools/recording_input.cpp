#include "recording_input.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/mcap/mcap_run_logs.hpp"
#include "teleop/io/run_logs.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;

// The files of a merged run, as io::write_run_results writes them.
void write_results(const config::Scenario& s, const fs::path& out, io::MergedLogs& m,
                   const nlohmann::json& runtime, double wall) {
  io::add_cut_metrics(s, m);
  const io::ControllerSummary c = io::run_controller_summary(s, s.controller_type, m, wall);
  fs::create_directories(out);
  m.log.write_csv((out / (s.controller_type + ".csv")).string());
  if (m.cut) m.cut_path.write_csv((out / ("cut_" + s.controller_type + ".csv")).string());
  io::write_json((out / "summary.json").string(), io::run_summary_json(s, c, runtime));
  io::write_json((out / "scenario.json").string(), s.json);
}

}  // namespace

bool is_recording_path(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  return p.extension() == ".mcap" && !fs::is_directory(p, ec);
}

std::string default_recording_out(const std::string& path) {
  fs::path p(path);
  return p.replace_extension().string();
}

int merge_recording_file(const char* cmd, const RecordingMergeOptions& o, std::string& out_dir) {
  const fs::path file(o.path);
  const std::string config =
      o.config.empty() ? (file.parent_path() / "scenario.json").string() : o.config;
  out_dir = o.out.empty() ? default_recording_out(o.path) : o.out;
  mcap::Recording rec;
  try {
    rec = mcap::read_recording(o.path, o.pair);
  } catch (const mcap::McapError& e) {
    std::cerr << cmd << ": " << e.what() << "\n"
              << cmd << ": `teleop record --check " << o.path
              << "` shows how much of it is readable (docs/recording.md)\n";
    return kExitUsage;
  }
  config::Scenario s;
  try {
    s = config::load_scenario(config, o.sets);
  } catch (const config::ConfigError& e) {
    std::cerr << cmd << ": " << e.what() << " (the scenario the recorded programs ran; --config)\n";
    return kExitUsage;
  }
  std::vector<std::string> warnings;
  try {
    io::MergedLogs m = mcap::merge_recording(rec, s);
    warnings = m.warnings;
    const nlohmann::json rt = mcap::recording_runtime_json(rec, warnings);
    const double wall = static_cast<double>(s.ticks()) * s.control_period;
    write_results(s, out_dir, m, rt, wall);
    for (const std::string& w : warnings) std::fprintf(stderr, "%s: warning: %s\n", cmd, w.c_str());
    print_run_result(s, s.controller_type, m, rt, wall);
    std::printf("wrote %s/summary.json and %s.csv from %s (pair %u)\n", out_dir.c_str(),
                s.controller_type.c_str(), o.path.c_str(), rec.pair.pair);
  } catch (const std::exception& e) {
    std::cerr << cmd << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace teleop::tools
