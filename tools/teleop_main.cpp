// `teleop`: the user's entry to the framework (docs/system.md, "Processes").
#include <map>

#include "commands.hpp"
#include "teleop/runtime/run_main.hpp"

namespace {

constexpr const char* kDescription =
    "teleop - bilateral teleoperation under time-varying delay.\n"
    "Batch simulation, distributed runs, stability checks and reports for the scenario "
    "configs in config/.";

// The subcommands on app; the action runs the one parsed.
teleop::runtime::Action add_subcommands(CLI::App& app) {
  app.require_subcommand(1);
  auto actions = std::make_shared<std::map<CLI::App*, teleop::runtime::Action>>();
  auto add = [&](const char* name, const char* help, auto adder) {
    CLI::App* sub = app.add_subcommand(name, help);
    (*actions)[sub] = adder(*sub);
  };
  add("sim", "run a scenario in-process (deterministic batch simulator)",
      teleop::tools::add_sim_command);
  add("run",
      "run a scenario distributed: teleop-leader, teleop-follower and teleop-channel over "
      "DDS on this machine, in real time",
      teleop::tools::add_run_command);
  add("check", "check Theorem 1 (paper eq. 18) and the delay profiles of a scenario",
      teleop::tools::add_check_command);
  add("report", "draw the paper's figures (PNG) from a run directory",
      teleop::tools::add_report_command);
  add("merge",
      "the results of a distributed run (summary.json, the merged CSV) from the programs' "
      "files in a run directory",
      teleop::tools::add_merge_command);
  add("sweep",
      "parameter studies: run a base scenario over axes of values on all cores, with a "
      "stability verdict per point (docs/sweep.md)",
      teleop::tools::add_sweep_command);
  add("pki", "make and check the PKI of a secure deployment (DDS Security, docs/security.md)",
      teleop::tools::add_pki_command);
  add("record", "record a running deployment's topics to an MCAP file (docs/recording.md)",
      teleop::tools::add_record_command);
  add("view", "serve a running deployment live to Foxglove over WebSocket (docs/view.md)",
      teleop::tools::add_view_command);
  return [actions] {
    for (auto& [sub, action] : *actions)
      if (sub->parsed()) return action();
    return teleop::kExitUsage;
  };
}

}  // namespace

int main(int argc, char** argv) {
  return teleop::runtime::run_main("teleop", argc, argv, kDescription, add_subcommands);
}
