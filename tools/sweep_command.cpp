// `teleop sweep SPEC`: parameter studies over a base scenario (docs/sweep.md).
#include <csignal>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "sweep_merge.hpp"
#include "sweep_run.hpp"
#include "teleop/util/error.hpp"

namespace teleop::tools {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_sweep_signal(int) { g_stop.store(true); }

struct SweepOptions {
  std::string spec;
  std::string shard = "1/1";
  std::vector<std::string> plugins;
  sweep::RunOptions run;
  std::string merge_out;
  std::vector<std::string> merge_dirs;
};

int run_sweep_command(SweepOptions& o) {
  if (o.spec.empty()) throw InputError("a SPEC (the sweep's JSON) is needed; see --help");
  load_plugins(o.plugins);
  try {
    sweep::parse_shard(o.shard, o.run.shard_k, o.run.shard_n);
  } catch (const InputError& e) {
    throw config::ConfigError("--shard", e.what());
  }
  sweep::Spec spec;
  try {
    spec = sweep::load_spec(o.spec);
  } catch (const config::ConfigError& e) {
    throw e.in_file(o.spec);
  }
  if (o.run.out.empty()) o.run.out = "out/sweep_" + std::filesystem::path(o.spec).stem().string();
  std::signal(SIGINT, on_sweep_signal);
  std::signal(SIGTERM, on_sweep_signal);
  return sweep::run_sweep(spec, o.run, g_stop);
}

}  // namespace

Action add_sweep_command(CLI::App& app) {
  auto o = std::make_shared<SweepOptions>();
  app.add_option("spec", o->spec,
                 "sweep spec JSON (docs/sweep.md), e.g. config/sweeps/exact_p_d.json");
  app.add_option("--out", o->run.out, "sweep directory (default: out/sweep_<spec name>)");
  app.add_option("--jobs", o->run.jobs,
                 "points run at once, one thread each (default: one per core)")
      ->check(CLI::Range(1, 4096));
  app.add_flag("--resume", o->run.resume,
               "keep the rows of an earlier, interrupted run in --out and run the others");
  app.add_option("--shard", o->shard, "run every N-th point, starting at the K-th (1-based)")
      ->type_name("K/N");
  app.add_flag("--quiet", o->run.quiet, "no progress line");
  add_plugin_option(app, o->plugins);
  CLI::App* merge = app.add_subcommand(
      "merge", "join the results.csv of the shards of one sweep (checks they are one spec's)");
  merge->add_option("--out", o->merge_out, "the merged sweep directory")->required();
  merge->add_option("dirs", o->merge_dirs, "the shards' sweep directories")->required();
  return [o, merge] {
    if (merge->parsed()) return sweep::merge_sweeps(o->merge_out, o->merge_dirs);
    return run_sweep_command(*o);
  };
}

}  // namespace teleop::tools
