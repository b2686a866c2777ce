#pragma once

// teleop-channel's run time (docs/system.md, "The channel"; docs/channel.md): the relay of
// one or several pairs' state topics through runtime::ChannelCore, its release thread, the
// 10 Hz stats/status loop, channel.csv and channel.json.

#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/runtime/program.hpp"

namespace teleop::runtime {

/// What teleop-channel reads from its files before it creates any DDS entity.
struct ChannelConfig {
  config::Scenario scenario;  // --config with --set and --duration
  /// With --pair-set: one scenario per entry of o.pairs, in order, each with that pair's
  /// overrides after the common ones (load_pair_scenarios). Empty without --pair-set.
  std::vector<config::Scenario> pair_scenarios;
};

/// Loads the --plugin libraries (once), the scenario and, with --pair-set, every pair's
/// scenario; applies --cpus and creates --out (set_up_program). Throws InputError
/// (config::ConfigError for the scenario) on bad input: exit 2.
void load_channel_config(ProgramOptions& o, ChannelConfig& c);

/// The whole program: teleop-channel's main, on run_main (src/runtime/run_main.hpp). In order:
/// the command line, load_channel_config, the channel core of every pair and channel.csv (a
/// setup the core refuses exits 2), the DDS participant, writers and readers, the 10 Hz loop
/// until the run is over (the scenario's duration after the endpoints matched, plus the
/// largest delay bound) or SIGINT/SIGTERM, then channel.json. Returns the process exit code,
/// every error printed as one line "teleop-channel: <reason>": 0 done or stopped by a signal,
/// 1 a file could not be written, 2 a bad command line, scenario or --pair-set, 3 DDS failure
/// or no peer within --match-timeout.
int channel_main(int argc, char** argv);

}  // namespace teleop::runtime
