#pragma once
// `teleop run`'s plan (docs/usage.md, "Distributed, on this machine"): the scenario exactly as
// the programs will see it, the folders and files of the run, and the processes to start with
// their arguments. Pure functions of the options, the scenario and the run's context (domain,
// t = 0, transports, PKI): nothing here starts a process, touches DDS or writes a file, so a
// test can hold the command lines of a run to what the programs expect (test_run_plan).
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"

namespace teleop::tools {

/// The command line of `teleop run` (run_command.cpp registers it).
struct RunOptions {
  std::string config;
  std::string controller;
  double duration = 0.0;
  std::vector<std::string> sets;
  std::vector<std::string> plugins;
  std::string out;
  int domain = -1;
  int pairs = 1;
  std::string dds_config;
  std::string fastdds_config;               // --fastdds-config: the Fast DDS XML profile file
  std::string transport = "cyclonedds";     // --transport: one name, or role=name,...
  std::string cpus;                         // --cpus, passed on to the three programs
  int rx_priority = -1;                     // --rx-priority, passed on; -1 = the programs' default
  std::string security;                     // --security DIR: an existing PKI, passed on
  bool secure = false;                      // --secure: a throw-away PKI for this run
  std::string data_protection = "encrypt";  // --secure's governance: encrypt | sign
  bool record = false;                      // --record: DIR/run.mcap by `teleop record`
  /// --recorder-priority: the recorder's SCHED_FIFO priority (teleop record --rt-priority),
  /// below the programs' 80 (their loops) and above normal work; 0 = normal scheduling.
  int recorder_priority = 10;
  /// --device: "" (the scenario's device keys), "leader", "follower" or "both": those sides'
  /// devices run as teleop-device beside their endpoints (docs/devices.md).
  std::string device;
  bool quiet = false;
};

/// The --set overrides the programs get: the user's, then --controller and --duration as
/// "controller.type=NAME" and "duration=S" (%.17g, so the value survives the round trip),
/// then --device as "device.<side>=external" for each side it names.
std::vector<std::string> scenario_overrides(const RunOptions& o);

/// The folders and files of a run: DIR (--out, else out/<scenario name>-run) and, with more
/// than one pair, DIR/pair-<P>/ for each pair's files.
struct RunLayout {
  std::filesystem::path out;
  std::vector<std::filesystem::path> pair_dirs;  // one per pair; each == out for one pair

  /// DIR/<role>.log; with several pairs an endpoint's is DIR/<role>-<P>.log.
  std::filesystem::path log(const std::string& role, int pair) const;
  /// The files a previous run left that must not pass for this run's if a program fails
  /// early (the programs' logs and the merged results; with `record` DIR/run.mcap).
  std::vector<std::filesystem::path> stale_files(const std::string& controller,
                                                 bool record = false) const;
  /// DIR/run.mcap, where --record writes.
  std::filesystem::path recording() const { return out / "run.mcap"; }
  /// Where the scenario the programs load is written: DIR/scenario.json, and with several
  /// pairs each pair-<P>/scenario.json too.
  std::vector<std::filesystem::path> scenario_files() const;
};
RunLayout run_layout(const RunOptions& o, const config::Scenario& s);

/// What the plan needs that is decided when the run starts.
struct RunContext {
  std::filesystem::path bin;  // where teleop, teleop-leader, ... are
  int domain = 0;
  std::int64_t start_at_ns = 0;                   // t = 0, CLOCK_REALTIME
  std::map<std::string, std::string> transports;  // role -> transport (parse_transport_spec)
  std::string security_dir;                       // "" = no DDS Security
};

/// One process of the run.
struct ProcessSpec {
  std::string
      role;  // "channel", "follower", "leader", "recorder", "device-leader", "device-follower"
  std::uint32_t pair = 0;
  std::filesystem::path program;
  std::vector<std::string> args;  // without the program itself
  std::filesystem::path log;      // its stdout and stderr
  /// The recorder: stopped (SIGINT) only once the programs have ended, and its failure is
  /// reported ("the recording stopped") but ends nothing.
  bool auxiliary = false;
};

struct RunPlan {
  config::Scenario scenario;
  RunLayout layout;
  RunContext context;
  /// Start order: the recorder (with --record: its readers exist before t = 0), the channel,
  /// then per pair follower and leader, each after its teleop-device when its side's device
  /// is external (the scenario's device keys, as --device set them).
  std::vector<ProcessSpec> processes;
};

/// The processes of the run: each program gets the config, plugins (absolute paths), the
/// --set overrides but duration (as --duration), --domain, --start-at, --quiet, --cpus,
/// --rx-priority, --security, its own --transport and --out/--pair (the channel every pair).
/// With --record, `teleop record` (ctx.bin/teleop) on the domain and the channel's transport,
/// every pair, the scenario's device.namespace, --rt-priority o.recorder_priority, --security
/// as the programs, --out DIR/run.mcap, its output in recorder.log.
/// An external side's endpoint also gets --device external, and its teleop-device
/// (ctx.bin/teleop-device --role SIDE) the endpoint's arguments with the transport of
/// "device-<side>" in ctx.transports (default: its endpoint's), its output in
/// device-<side>.log.
RunPlan make_run_plan(const RunOptions& o, const config::Scenario& s, const RunContext& ctx);

/// teleop run --transport: "cyclonedds" or "fastdds" for the three programs, or
/// "leader=fastdds,channel=cyclonedds,..." (a role not named: cyclonedds). The map has the
/// keys leader, channel, follower, and device-leader, device-follower when named (a device
/// not named takes its endpoint's). Throws std::invalid_argument with the reason.
std::map<std::string, std::string> parse_transport_spec(const std::string& spec);

}  // namespace teleop::tools
