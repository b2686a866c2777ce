#pragma once

#include <CLI/CLI.hpp>

// The `teleop` subcommands. Each registers its options on `app` and returns the action
// to run after parsing; an action returns the process exit code:
// 0 success, 1 a check failed or the run failed, 2 bad input (config, command line);
// `teleop run` also 3 (DDS failure) and 130 (interrupted).
namespace teleop::tools {

using Action = std::function<int()>;

Action add_sim_command(CLI::App& app);
Action add_check_command(CLI::App& app);
Action add_report_command(CLI::App& app);
Action add_run_command(CLI::App& app);

/// Exit code for bad input.
constexpr int kExitUsage = 2;

}  // namespace teleop::tools
