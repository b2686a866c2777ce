#pragma once

// What teleop-leader, teleop-follower and teleop-channel share: the options of the command
// line of issue 3 ("Programs' command lines"; the CLI11 parser is the runtime's private
// src/runtime/program_options.hpp), their start-up (plugins, scenario, --cpus, --out), the
// stop signal, the session id and the transport check. The clocks are runtime/clock.hpp,
// the real-time set-up runtime/realtime.hpp (both included here for the code that used
// to find them in this header).
//   teleop-<role> --config FILE [--set K=V]... --domain N [--pair ID]
//                 [--start-at EPOCH_NS] [--duration S] --out DIR [--plugin PATH]...

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/runtime/clock.hpp"
#include "teleop/runtime/realtime.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::runtime {

struct ProgramOptions {
  std::string config;
  std::vector<std::string> overrides;    // --set K=V, in order
  std::vector<std::string> plugins;      // --plugin PATH: controller/delay types (registry.hpp)
  int domain = -1;                       // required
  std::vector<std::uint32_t> pairs{0};   // --pair (the channel accepts several)
  std::vector<std::string> pair_sets;    // channel: --pair-set ID:K=V, one pair's override
  std::int64_t start_at_ns = 0;          // CLOCK_REALTIME epoch ns; 0 = start when matched
  double duration = -1.0;                // s; < 0 = the scenario's duration
  std::string out;                       // required
  double match_timeout = 10.0;           // s to wait for DDS peers before exit 3
  int rt_priority = 80;                  // SCHED_FIFO priority of the loop thread; 0 = none
  int rx_priority = -1;                  // of Cyclone's receive threads; -1 = receive_priority()
  int spin_us = 0;                       // endpoints: sleep to deadline − spin, then busy-wait
  std::string cpus;                      // --cpus: CPU list of the process ("" = all)
  std::string security;                  // --security DIR: DDS Security PKI ("" = config's)
  std::string transport = "cyclonedds";  // --transport: cyclonedds | fastdds (transport_factory)
  bool quiet = false;
};

/// Loads plugin libraries (--plugin PATH) into config::Registry::global() with
/// config::load_plugins; prints "<program>: --plugin: <reason>" and returns false when one
/// fails (the caller exits kExitUsage). The one plugin loader of the three programs and of
/// every `teleop` subcommand.
bool load_plugins(const char* program, const std::vector<std::string>& paths);

/// load_plugins of o.plugins.
inline bool load_program_plugins(const char* program, const ProgramOptions& o) {
  return load_plugins(program, o.plugins);
}

/// --cpus: pins the process (set_cpu_affinity of parse_cpu_list); nothing without --cpus.
/// Call it first in main, while it is the only thread. Prints "<program>: --cpus …: reason"
/// and returns false on a bad list (the caller exits kExitUsage).
bool pin_program_cpus(const char* program, const ProgramOptions& o);

/// Loads the plugins and the scenario with the overrides (--duration as duration=…) and
/// sets o.duration to the scenario's; no other effect. Prints "<program>: <reason>" and
/// returns false on bad input (the caller exits kExitUsage).
bool read_program_scenario(const char* program, ProgramOptions& o, config::Scenario& s);

/// Creates the --out directory (and its parents); prints the reason and returns false if
/// it cannot.
bool create_program_out_dir(const char* program, const ProgramOptions& o);

/// A program's start-up in order: pin_program_cpus, read_program_scenario,
/// create_program_out_dir; false at the first that fails.
bool set_up_program(const char* program, ProgramOptions& o, config::Scenario& s);

/// The old name of set_up_program (it pins CPUs and creates --out, which a loader's name
/// does not say); kept only so that code written against it still compiles. Use
/// set_up_program.
inline bool load_program_scenario(const char* program, ProgramOptions& o, config::Scenario& s) {
  return set_up_program(program, o, s);
}

/// The channel's per-pair scenarios (after the plugins): for each of o.pairs, the scenario with
/// o.overrides and then that pair's --pair-set overrides. Prints the reason and returns false on
/// bad input (an ID not among the pairs, a malformed entry, a config error).
bool load_pair_scenarios(const char* program, const ProgramOptions& o,
                         std::vector<config::Scenario>& out);

/// A random 64-bit session id, never 0, from the kernel's generator (getrandom): what the
/// endpoints send in every sample so that receivers can tell one run of a sender from the
/// next, or from a second sender (docs/system.md, "Wire types").
std::uint64_t new_session_id();

/// SIGINT and SIGTERM set the returned flag (and nothing else: async-signal-safe).
const std::atomic<bool>& install_stop_signals();

/// Points CYCLONEDDS_URI at nothing new: checks it is set and says which file is used
/// (programs refuse to run on Cyclone's default configuration, which would use the
/// machine's external interface). Returns false with a message if unset.
bool check_dds_environment(const char* program);

/// The --transport check of the three programs (docs/transport.md): the transport is built in,
/// its configuration is the project's own (transport_environment_problem: CYCLONEDDS_URI, or
/// TELEOP_FASTDDS_PROFILES and no Fast DDS default profile). DDS Security works on both
/// (docs/security.md). Prints "<program>: transport T, configuration FILE" and returns true, or
/// prints the reason naming the option or the variable and returns false (the caller exits 2).
bool check_transport(const char* program, const std::string& transport);

}  // namespace teleop::runtime
