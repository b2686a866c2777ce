#include "teleop/runtime/program.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/random.h>
#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "program_options.hpp"
#include "teleop/config/json_reader.hpp"
#include "teleop/transport/transport_factory.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true); }

}  // namespace

void add_program_options(CLI::App& app, ProgramOptions& o, bool multi_pair) {
  app.add_option("--config", o.config, "scenario JSON, e.g. config/paper.json")->required();
  app.add_option("--set", o.overrides,
                 "override a config value, K=V (repeatable), e.g. --set runtime.clock_sync=none "
                 "--set delay.forward=@config/profiles/lte.json");
  app.add_option("--domain", o.domain, "DDS domain id of the run (0..230)")
      ->required()
      ->check(CLI::Range(0, 230));
  if (multi_pair) {
    app.add_option("--pair", o.pairs, "teleoperation pair id to relay (repeatable; default 0)")
        ->check(CLI::Range(0u, 1'000'000u));
    app.add_option("--pair-set", o.pair_sets,
                   "ID:K=V, an override for one pair only (repeatable), e.g. --pair-set "
                   "1:delay.forward=@config/profiles/lte.json");
  } else {
    app.add_option("--pair", o.pairs[0], "teleoperation pair id (default 0)")
        ->check(CLI::Range(0u, 1'000'000u));
  }
  app.add_option("--start-at", o.start_at_ns,
                 "CLOCK_REALTIME epoch ns of t = 0, shared by the three programs (needs "
                 "synchronized clocks across machines); default: start when the DDS peers "
                 "are matched")
      ->check(CLI::PositiveNumber);
  app.add_option("--duration", o.duration, "run time in s (default: the scenario's duration)")
      ->check(CLI::PositiveNumber);
  app.add_option("--out", o.out, "output directory for <role>.csv and <role>.json")->required();
  app.add_option("--match-timeout", o.match_timeout,
                 "s to wait for the DDS peers before giving up with exit code 3 (default 10)")
      ->check(CLI::PositiveNumber);
  app.add_option("--rt-priority", o.rt_priority,
                 "SCHED_FIFO priority of the real-time thread, 1..99, 0 = normal scheduling "
                 "(default 80; needs root or CAP_SYS_NICE, else a warning and normal scheduling)")
      ->check(CLI::Range(0, 99));
  app.add_option("--rx-priority", o.rx_priority,
                 "SCHED_FIFO priority of Cyclone DDS's receive threads, 0 = normal scheduling "
                 "(default: --rt-priority; one above it gives the lowest latency when a "
                 "pair's three programs share one CPU, see --cpus)")
      ->check(CLI::Range(0, 99));
  app.add_option("--spin-us", o.spin_us,
                 "wake this many µs before each deadline (tick or release) and busy-wait the "
                 "rest (0 = sleep to the deadline, the default): trades CPU for jitter on "
                 "machines whose timer wake-up latency is high")
      ->check(CLI::Range(0, 900));
  app.add_option("--cpus", o.cpus,
                 "CPUs this process and all its threads may run on, as taskset -c takes them "
                 "(e.g. 0, 0-1, 0,2; default: all)")
      ->type_name("LIST");
  app.add_option("--plugin", o.plugins,
                 "shared library adding controller or delay types (repeatable; "
                 "docs/config.md, \"Plugins\")")
      ->type_name("PATH");
  app.add_option("--security", o.security,
                 "DDS Security: the directory with this program's credentials (teleop pki "
                 "init/export; docs/security.md); default: the config's security.dir, none if "
                 "unset")
      ->type_name("DIR");
  app.add_option("--transport", o.transport,
                 "DDS implementation of this program: cyclonedds (default) or fastdds; either "
                 "talks to the other on the wire (docs/transport.md). Fast DDS reads the profile "
                 "file named by TELEOP_FASTDDS_PROFILES, Cyclone the file in CYCLONEDDS_URI")
      ->check(CLI::IsMember(transport::transport_names()));
  app.add_flag("--quiet", o.quiet, "no progress output on stderr");
}

void load_plugins(const std::vector<std::string>& paths) {
  try {
    config::load_plugins(paths);
  } catch (const std::runtime_error& e) {
    throw config::ConfigError("--plugin", e.what());
  }
}

void pin_program_cpus(const ProgramOptions& o) {
  if (o.cpus.empty()) return;
  try {
    set_cpu_affinity(parse_cpu_list(o.cpus));
  } catch (const std::exception& e) {
    throw InputError("--cpus " + o.cpus + ": " + e.what());
  }
}

void read_program_scenario(ProgramOptions& o, config::Scenario& s) {
  // --duration is the scenario's duration, checked against its range like any other.
  if (o.duration > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "duration=%.17g", o.duration);
    o.overrides.emplace_back(buf);
  }
  load_plugins(o.plugins);
  s = config::load_scenario(o.config, o.overrides);
  o.duration = s.duration;
}

void create_program_out_dir(const ProgramOptions& o) {
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) throw InputError("--out " + o.out + ": " + ec.message());
}

void set_up_program(ProgramOptions& o, config::Scenario& s) {
  // The CPUs first, while this is the only thread: the threads started later (Cyclone's,
  // the log writer) inherit the mask.
  pin_program_cpus(o);
  read_program_scenario(o, s);
  create_program_out_dir(o);
}

namespace {

// The pair ID of a --pair-set entry ID:K=V (its colon at `colon`), or throws.
std::uint32_t pair_set_id(const std::string& entry, std::size_t colon) {
  const InputError bad("--pair-set " + entry +
                       ": expected ID:K=V, e.g. 1:delay.forward.value=0.05");
  if (colon == std::string::npos || colon == 0) throw bad;
  try {
    std::size_t used = 0;
    const unsigned long v = std::stoul(entry.substr(0, colon), &used);
    if (used != colon || v > 1'000'000ul) throw bad;
    return static_cast<std::uint32_t>(v);
  } catch (const std::logic_error&) {  // stoul: not a number, out of range
    throw bad;
  }
}

}  // namespace

std::vector<config::Scenario> load_pair_scenarios(const ProgramOptions& o) {
  load_plugins(o.plugins);
  std::vector<std::vector<std::string>> per(o.pairs.size(), o.overrides);
  for (const std::string& e : o.pair_sets) {
    const std::size_t colon = e.find(':');
    const std::uint32_t id = pair_set_id(e, colon);
    const auto at = std::find(o.pairs.begin(), o.pairs.end(), id);
    if (at == o.pairs.end())
      throw InputError("--pair-set " + e + ": pair " + std::to_string(id) +
                       " is not relayed (add --pair " + std::to_string(id) + ")");
    per[static_cast<std::size_t>(at - o.pairs.begin())].push_back(e.substr(colon + 1));
  }
  std::vector<config::Scenario> out;
  for (std::size_t i = 0; i < o.pairs.size(); ++i) {
    try {
      out.push_back(config::load_scenario(o.config, per[i]));
    } catch (const config::ConfigError& err) {
      throw InputError("pair " + std::to_string(o.pairs[i]) + ": " + err.what());
    }
  }
  return out;
}

const std::atomic<bool>& install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking wait returns EINTR and sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

void check_dds_environment() {
  const std::string problem = transport::transport_environment_problem(transport::kCycloneDds);
  if (!problem.empty()) throw InputError(problem);
}

void check_transport(const char* program, const std::string& transport) {
  if (!transport::transport_built(transport))
    throw InputError("--transport " + transport +
                     ": not in this build (configure with -DTELEOP_WITH_FASTDDS=ON)");
  const std::string problem = transport::transport_environment_problem(transport);
  if (!problem.empty()) throw InputError("--transport " + transport + ": " + problem);
  // Always, --quiet or not: the logs of a run say which vendor and which file each program used.
  std::cerr << program << ": transport " << transport << ", configuration "
            << transport::transport_config(transport) << "\n";
}

std::uint64_t new_session_id() {
  std::uint64_t id = 0;
  while (id == 0) {
    const ssize_t n = getrandom(&id, sizeof id, 0);
    if (n != static_cast<ssize_t>(sizeof id)) {
      if (n < 0 && errno == EINTR) continue;
      throw RunError(std::string("getrandom: ") + std::strerror(errno));
    }
  }
  return id;
}

}  // namespace teleop::runtime
