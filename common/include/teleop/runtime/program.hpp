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

// The loaders below throw, and print nothing but the progress lines they name: the errors
// reach the programs' run_main (src/runtime/run_main.hpp), which prints "<program>: <what()>"
// and exits with the error's code (docs/usage.md, "Exit codes").

/// Loads plugin libraries (--plugin PATH) into config::Registry::global() with
/// config::load_plugins. Throws config::ConfigError at "--plugin" (exit 2) when one fails. The
/// one plugin loader of the three programs and of every `teleop` subcommand.
void load_plugins(const std::vector<std::string>& paths);

/// --cpus: pins the process (set_cpu_affinity of parse_cpu_list); nothing without --cpus.
/// Call it first in main, while it is the only thread. Throws InputError
/// "--cpus LIST: reason" (exit 2) on a list that cannot be applied.
void pin_program_cpus(const ProgramOptions& o);

/// Loads the plugins and the scenario with the overrides (--duration as duration=…) and
/// sets o.duration to the scenario's; no other effect. Throws on bad input (an InputError:
/// config::ConfigError for the scenario, exit 2).
void read_program_scenario(ProgramOptions& o, config::Scenario& s);

/// Creates the --out directory (and its parents). Throws InputError "--out DIR: reason"
/// (exit 2) if it cannot.
void create_program_out_dir(const ProgramOptions& o);

/// A program's start-up in order: pin_program_cpus, read_program_scenario,
/// create_program_out_dir; throws the first one's error.
void set_up_program(ProgramOptions& o, config::Scenario& s);

/// The channel's per-pair scenarios (after the plugins): for each of o.pairs, the scenario with
/// o.overrides and then that pair's --pair-set overrides. Throws InputError (exit 2) on bad
/// input: an ID not among the pairs, a malformed entry, a config error (with "pair ID: " in
/// front).
std::vector<config::Scenario> load_pair_scenarios(const ProgramOptions& o);

/// A random 64-bit session id, never 0, from the kernel's generator (getrandom): what the
/// endpoints send in every sample so that receivers can tell one run of a sender from the
/// next, or from a second sender (docs/system.md, "Wire types").
std::uint64_t new_session_id();

/// SIGINT and SIGTERM set the returned flag (and nothing else: async-signal-safe).
const std::atomic<bool>& install_stop_signals();

/// Checks that CYCLONEDDS_URI is set (programs refuse to run on Cyclone's default
/// configuration, which would use the machine's external interface). Throws InputError with
/// what to set (exit 2) if it is not.
void check_dds_environment();

/// The --transport check of the three programs (docs/transport.md): the transport is built in,
/// its configuration is the project's own (transport_environment_problem: CYCLONEDDS_URI, or
/// TELEOP_FASTDDS_PROFILES and no Fast DDS default profile). DDS Security works on both
/// (docs/security.md). Prints the progress line "<program>: transport T, configuration FILE",
/// or throws InputError "--transport T: reason" naming the option or the variable (exit 2).
void check_transport(const char* program, const std::string& transport);

}  // namespace teleop::runtime
