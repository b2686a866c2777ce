// `teleop merge DIR`: the results of a distributed run from the programs' files, for runs
// that `teleop run` did not start (deploy/netns/run.sh, the programs by hand on several
// machines with the files gathered in one folder; docs/deploy.md). What `teleop run`
// writes after its programs end, with the same code (io::write_run_results):
// DIR/<controller>.csv and DIR/summary.json from DIR/leader.csv, follower.csv,
// leader.json, follower.json and channel.json.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "recording_input.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/io/run_logs.hpp"

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;
constexpr const char* kCmd = "teleop merge";

struct MergeOptions {
  std::string dir;
  std::string config;  // default DIR/scenario.json
  std::vector<std::string> sets;
  double duration = 0.0;
  std::string channel_json;  // default DIR/channel.json
  long pair = -1;
  std::vector<std::string> plugins;
  std::string out;  // FILE.mcap only
};

int run_merge(const MergeOptions& o) {
  load_plugins(o.plugins);
  const fs::path dir(o.dir);
  std::vector<std::string> sets = o.sets;
  if (o.duration > 0) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "duration=%.17g", o.duration);
    sets.emplace_back(buf);
  }
  if (is_recording_path(o.dir)) {  // FILE.mcap (docs/recording.md, "Recordings as input")
    std::string written;
    return merge_recording_file(kCmd, {o.dir, o.config, sets, o.out, o.pair}, written);
  }
  const std::string config = o.config.empty() ? (dir / "scenario.json").string() : o.config;
  config::Scenario s;
  try {
    s = config::load_scenario(config, sets);
  } catch (const config::ConfigError& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return kExitUsage;
  }
  const std::string channel =
      o.channel_json.empty() ? (dir / "channel.json").string() : o.channel_json;
  std::vector<std::string> warnings;
  try {
    // The real run time of a run at 1/h Hz is its simulated time.
    const double wall = static_cast<double>(s.ticks()) * s.control_period;
    const io::RunResults r =
        io::write_run_results(s, dir.string(), channel, o.pair, wall, warnings);
    for (const std::string& w : warnings)
      std::fprintf(stderr, "%s: warning: %s\n", kCmd, w.c_str());
    print_run_result(s, s.controller_type, r.merged, r.runtime, wall);
    std::printf("wrote %s/summary.json and %s.csv\n", dir.string().c_str(),
                s.controller_type.c_str());
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

Action add_merge_command(CLI::App& app) {
  auto o = std::make_shared<MergeOptions>();
  app.add_option("dir", o->dir,
                 "run directory with leader.csv, follower.csv, leader.json, "
                 "follower.json (and channel.json), or a recording FILE.mcap (teleop record)")
      ->required();
  app.add_option("--out", o->out,
                 "with FILE.mcap: the folder to write (default: FILE without .mcap)");
  app.add_option("--config", o->config,
                 "the scenario the programs ran (default: DIR/scenario.json); give the same "
                 "--set and --duration as they had");
  app.add_option("--set", o->sets, "override a config field: path=value")->type_name("K=V");
  app.add_option("--duration", o->duration, "the programs' --duration in s")
      ->check(CLI::PositiveNumber);
  app.add_option("--channel-json", o->channel_json,
                 "the channel's summary (default: DIR/channel.json)");
  app.add_option("--pair", o->pair,
                 "the pair's counters of a channel that relayed several (default: its "
                 "totals); with FILE.mcap the pair to merge (default: the recording's only one)")
      ->check(CLI::Range(0L, 1'000'000L));
  add_plugin_option(app, o->plugins);
  app.footer(
      "Writes DIR/<controller>.csv (the `teleop sim` columns) and DIR/summary.json (the "
      "`teleop sim` schema plus \"runtime\"), as `teleop run` does after its programs end; "
      "the metrics are computed by the batch simulator's code.\n"
      "With FILE.mcap: the same from the recording's state samples (the scenario: "
      "--config, default scenario.json beside FILE), into --out.\n"
      "Exit: 0 done, 1 logs missing or malformed, 2 bad configuration or a truncated or "
      "corrupt recording.");
  return [o] { return run_merge(*o); };
}

}  // namespace teleop::tools
