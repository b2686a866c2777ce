#pragma once

// What teleop-leader, teleop-follower and teleop-channel share: the command line of
// issue 3 ("Programs' command lines"), clocks, the stop signal and the exit codes.
//   teleop-<role> --config FILE [--set K=V]... --domain N [--pair ID]
//                 [--start-at EPOCH_NS] [--duration S] --out DIR [--plugin PATH]...

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <atomic>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::runtime {

struct ProgramOptions {
  std::string config;
  std::vector<std::string> overrides;   // --set K=V, in order
  std::vector<std::string> plugins;     // --plugin PATH: controller/delay types (registry.hpp)
  int domain = -1;                      // required
  std::vector<std::uint32_t> pairs{0};  // --pair (the channel accepts several)
  std::vector<std::string> pair_sets;   // channel: --pair-set ID:K=V, one pair's override
  std::int64_t start_at_ns = 0;         // CLOCK_REALTIME epoch ns; 0 = start when matched
  double duration = -1.0;               // s; < 0 = the scenario's duration
  std::string out;                      // required
  double match_timeout = 10.0;          // s to wait for DDS peers before exit 3
  int rt_priority = 80;                 // SCHED_FIFO priority of the loop thread; 0 = none
  int rx_priority = -1;                 // of Cyclone's receive threads; -1 = receive_priority()
  int spin_us = 0;                      // endpoints: sleep to deadline − spin, then busy-wait
  std::string cpus;                     // --cpus: CPU list of the process ("" = all)
  std::string security;                 // --security DIR: DDS Security PKI ("" = config's)
  std::string transport = "cyclonedds";  // --transport: cyclonedds | fastdds (transport_factory)
  bool quiet = false;
};

/// Registers the common options on app. multi_pair: --pair may repeat (the channel).
void add_program_options(CLI::App& app, ProgramOptions& o, bool multi_pair);

/// Loads the --plugin libraries into config::Registry::global(); prints
/// "<program>: <reason>" and returns false when one fails (the caller exits kExitUsage).
bool load_program_plugins(const char* program, const ProgramOptions& o);

/// Loads the plugins and the scenario with the overrides and checks the option values; prints
/// "<program>: <reason>" and returns false on bad input (the caller exits kExitUsage).
bool load_program_scenario(const char* program, ProgramOptions& o, config::Scenario& s);

/// The channel's per-pair scenarios (after the plugins): for each of o.pairs, the scenario with
/// o.overrides and then that pair's --pair-set overrides. Prints the reason and returns false on
/// bad input (an ID not among the pairs, a malformed entry, a config error).
bool load_pair_scenarios(const char* program, const ProgramOptions& o,
                         std::vector<config::Scenario>& out);

/// Parses a CPU list in the form taskset -c and the kernel's cpulist files use: "0",
/// "0-1", "0,2-3". Returns the CPU numbers, ascending, without repeats. Throws
/// std::invalid_argument with the reason for anything else.
std::vector<int> parse_cpu_list(const std::string& text);

/// Restricts the calling thread to `cpus`, and with it every thread it creates from then
/// on: called in main before any other thread exists (load_program_scenario does it for
/// --cpus), it pins the whole process, Cyclone DDS's threads included. Throws
/// std::system_error (EINVAL: none of the CPUs is online).
void set_cpu_affinity(const std::vector<int>& cpus);

/// What enter_realtime obtained: each program's <role>.json reports it as "realtime"
/// (realtime_json), so that a run in a container or on a machine without the rights says
/// whether its loop ran with SCHED_FIFO and locked memory.
struct RealtimeStatus {
  int requested_priority = 0;      // --rt-priority; 0 = real time not asked for
  bool sched_fifo = false;         // the loop's thread runs SCHED_FIFO requested_priority
  std::string sched_fifo_error;    // why not (strerror, or "not requested"); empty if obtained
  bool memory_locked = false;      // mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  std::string memory_lock_error;   // why not; empty if locked
  std::int64_t memlock_limit_bytes = -1;  // RLIMIT_MEMLOCK (soft) when it was tried; -1 = unlimited
  int receive_threads_promoted = -1;      // DDS receive threads made SCHED_FIFO; -1 = not tried
};

/// Real-time habits for the calling thread (the 1 kHz loop, the channel's release thread):
/// 1 ns timer slack, and SCHED_FIFO at `priority` (1..99; 0 = keep the normal policy).
/// Call it from that thread after the helper threads were started, so they keep the
/// normal policy. Also locks the process's memory (mlockall) so no page fault stalls the
/// loop. Failures (no permission, RLIMIT_MEMLOCK too small without CAP_IPC_LOCK) are
/// reported on stderr (the SCHED_FIFO one even when quiet), the run goes on without, and
/// the returned status says what was obtained.
RealtimeStatus enter_realtime(const char* program, int priority, bool quiet);

/// The "realtime" object of <role>.json: {"requested_priority", "sched_fifo",
/// "sched_fifo_error", "memory_locked", "memory_lock_error", "memlock_limit_bytes",
/// "receive_threads_promoted"} (errors null when obtained, the limit null when unlimited).
nlohmann::json realtime_json(const RealtimeStatus& s);

/// The threads of this process whose name (/proc/self/task/<tid>/comm) is one of `names`
/// switch to SCHED_FIFO `priority`; returns how many did. For Cyclone DDS's receive
/// threads ("recv", "recvUC", "recvMC"), which deliver the samples and run the listeners:
/// with SCHED_OTHER they wait behind every real-time loop of the machine. priority ≤ 0:
/// nothing. A failure (no permission) is reported once on stderr unless quiet.
int promote_threads(const char* program, std::initializer_list<const char*> names, int priority,
                    bool quiet);
/// The SCHED_FIFO priority of Cyclone's receive threads (--rx-priority): rx_priority if
/// given (>= 0), else the loop's rt_priority. Equal by default because that measured best
/// with many pairs on 2 vCPUs: one above the loops, the receive threads (the channel's
/// relay every pair's samples) starved the loops at 10 pairs (and with only the endpoints'
/// above, the channel's starved at 4 and 10). With a
/// pair's three programs on one CPU (--cpus), one above gives the lowest latency: a sample
/// arriving during a tick then does not wait for the tick (docs/results.md).
inline int receive_priority(int rt_priority, int rx_priority) noexcept {
  return rx_priority >= 0 ? rx_priority : (rt_priority > 0 ? rt_priority : 0);
}

/// promote_threads for Cyclone DDS 0.10's receive threads; call it after the bus exists.
int promote_dds_receive_threads(const char* program, int priority, bool quiet);

/// A random 64-bit session id, never 0, from the kernel's generator (getrandom): what the
/// endpoints send in every sample so that receivers can tell one run of a sender from the
/// next, or from a second sender (docs/system.md, "Wire types").
std::uint64_t new_session_id();

/// SIGINT and SIGTERM set the returned flag (and nothing else: async-signal-safe).
const std::atomic<bool>& install_stop_signals();

std::int64_t monotonic_ns() noexcept;
std::int64_t realtime_ns() noexcept;
/// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until t (retried on EINTR unless stop).
void sleep_until_monotonic(std::int64_t t_ns, const std::atomic<bool>* stop = nullptr) noexcept;
/// The monotonic time that corresponds to the CLOCK_REALTIME epoch time start_at_ns.
std::int64_t monotonic_from_realtime(std::int64_t realtime_ns_value) noexcept;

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
