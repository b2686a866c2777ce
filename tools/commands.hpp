#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "teleop/io/run_logs.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/run_main.hpp"
#include "teleop/util/exit_codes.hpp"

// The `teleop` subcommands. Each registers its options on `app` and returns the action
// to run after parsing; an action returns the process exit code (util/exit_codes.hpp).
namespace teleop::tools {

using runtime::Action;

Action add_sim_command(CLI::App& app);
Action add_check_command(CLI::App& app);
Action add_report_command(CLI::App& app);
Action add_run_command(CLI::App& app);
Action add_merge_command(CLI::App& app);
Action add_pki_command(CLI::App& app);
Action add_sweep_command(CLI::App& app);
Action add_record_command(CLI::App& app);
Action add_view_command(CLI::App& app);

// Shared by the subcommands (command_support.cpp).
/// How `teleop record` and `teleop view` join a running deployment.
struct JoinOptions {
  int domain = -1;
  std::string transport = "cyclonedds";
  std::string security;
  std::string identity = "recorder";
  std::vector<std::uint32_t> pairs;
  double duration = 0.0;  // s; 0 = until SIGINT/SIGTERM
  std::string ros_namespace = "/teleop";  // of the device boundary's topics
};
/// --domain, --transport, --security, --identity, --pair, --duration, --ros-namespace; `verb`
/// says what is done
/// with the topics ("record", "serve").
void add_join_options(CLI::App& app, JoinOptions& o, const std::string& verb);
/// --plugin PATH, repeatable: libraries that add controller and delay types.
void add_plugin_option(CLI::App& app, std::vector<std::string>& plugins);
/// --ros-namespace / --device-namespace: config::valid_ros_namespace, the form in the message.
CLI::Validator ros_namespace_validator(const std::string& name);
/// The plugin loader of the three programs (runtime/program.hpp): throws config::ConfigError
/// at "--plugin" (exit 2) when one fails, which run_main prints.
using runtime::load_plugins;
/// `--controller`: "" → {fallback}; "all" → every registered type (the five built-ins, then
/// the plugins'); else a comma-separated list of registered names, without repeats.
/// Throws config::ConfigError at "--controller" for an unknown name.
std::vector<std::string> controller_list(const std::string& spec, const std::string& fallback);
/// The result table of a distributed run (teleop run, teleop merge): the metrics, the
/// loops' and the channel's counters of the "runtime" object, wall = real run time (s), and
/// the cut metrics when the scenario has a cutting task.
void print_run_result(const config::Scenario& scenario, const std::string& controller,
                      const io::MergedLogs& m, const nlohmann::json& rt, double wall);
/// The cutting task's table (docs/simulation.md §7) below the metrics of teleop sim, teleop
/// run and teleop merge: one row per (controller, metrics); nothing when `rows` is empty.
void print_cut_table(const std::vector<std::pair<std::string, sim::CutMetrics>>& rows,
                     const config::Scenario& s);

}  // namespace teleop::tools
