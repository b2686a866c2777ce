// `teleop run`: the distributed run on this machine (docs/system.md, "Processes"; issue 3,
// item 6). Starts teleop-leader, teleop-follower and teleop-channel next to this executable
// on a fresh DDS domain with the loopback configuration and one --start-at, watches them
// through teleop/status, stops them on Ctrl-C, and then turns their logs into the
// `teleop sim` outputs (io/run_logs.hpp): <controller>.csv, summary.json (with the
// "runtime" counters), scenario.json. `teleop report DIR` works on the result.
//
// The parts: this file checks the command line and sets up the run's environment (DDS
// configuration, transports, PKI, the output folder); run_plan.cpp says what to start with
// which arguments; run_processes.cpp starts, watches and stops the processes; run_status.cpp
// prints the progress lines from teleop/status; run_results.cpp reads what is on disk.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "run_plan.hpp"
#include "run_processes.hpp"
#include "run_results.hpp"
#include "run_status.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/transport/transport_factory.hpp"

#ifndef TELEOP_SOURCE_DIR
#define TELEOP_SOURCE_DIR ""
#endif
#ifndef TELEOP_INSTALL_DATADIR
#define TELEOP_INSTALL_DATADIR "share/teleop"
#endif

namespace teleop::tools {
namespace {

namespace fs = std::filesystem;
using runtime::realtime_ns;

constexpr const char* kCmd = "teleop run";
// Between launching the programs and t = 0: process start and DDS discovery on loopback
// take well under a second; the rest is margin for a loaded 2-core machine.
constexpr std::int64_t kStartDelayNs = 2'000'000'000;
// With a Fast DDS program in the run: discovery across vendors took about 1 s here (Cyclone
// with Cyclone 5-9 ms; docs/transport.md), so one more second of margin.
constexpr std::int64_t kStartDelayFastDdsNs = 3'000'000'000;

// --secure: a PKI made for one run in a private temporary directory (docs/security.md, "How
// the programs use it"). The CA keys (init_pki's dir/ca/) are deleted as soon as the run's
// credentials are issued: the run needs only each identity's key and certificate. The rest
// is removed when the run ends; a run killed by SIGKILL cannot do that, so the directory
// holds a lock file the run keeps flock()ed while it lives (the kernel drops the lock when
// the process dies, however it dies), and each later --secure run first removes the
// directories whose lock it can take.
class ThrowAwayPki {
 public:
  static constexpr const char* kPrefix = "teleop-pki-";
  static constexpr const char* kLock = ".lock";

  ~ThrowAwayPki() {
    std::error_code ec;
    if (!dir_.empty()) fs::remove_all(dir_, ec);
    if (lock_fd_ >= 0) ::close(lock_fd_);
  }
  bool make(int pairs, security::DataProtection data, const std::string& device_namespace) {
    remove_abandoned(fs::temp_directory_path());
    std::string tmpl = (fs::temp_directory_path() / (std::string(kPrefix) + "XXXXXX")).string();
    if (mkdtemp(tmpl.data()) == nullptr) {
      std::fprintf(stderr, "%s: --secure: mkdtemp: %s\n", kCmd, std::strerror(errno));
      return false;
    }
    dir_ = tmpl;
    if (!lock()) return false;
    security::PkiOptions po;
    po.pairs = pairs;
    po.days = 1;
    po.ca_days = 1;
    po.data = data;
    po.device_namespace = device_namespace;
    try {
      (void)security::init_pki(dir_, po);
    } catch (const security::SecurityError& e) {
      std::fprintf(stderr, "%s: --secure: %s\n", kCmd, e.what());
      return false;
    }
    std::error_code ec;
    fs::remove_all(fs::path(dir_) / "ca", ec);
    if (ec) {
      std::fprintf(stderr, "%s: --secure: cannot delete the CA keys in %s/ca: %s\n", kCmd,
                   dir_.c_str(), ec.message().c_str());
      return false;
    }
    return true;
  }
  const std::string& dir() const { return dir_; }

 private:
  /// Removes the throw-away PKIs under `tmp` that no living run holds: this user's
  /// directories named kPrefix… whose lock file can be locked.
  static void remove_abandoned(const fs::path& tmp) {
    std::error_code ec;
    for (fs::directory_iterator it(tmp, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path d = it->path();
      struct stat st {};
      if (d.filename().string().rfind(kPrefix, 0) != 0 || ::lstat(d.c_str(), &st) != 0 ||
          !S_ISDIR(st.st_mode) || st.st_uid != ::geteuid())
        continue;
      const int fd = ::open((d / kLock).c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
      // No lock: its run is between mkdtemp and lock() and has no keys yet, or an older
      // teleop made it (left alone: whether its run lives cannot be told).
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {  // its run is gone
        std::error_code rm;
        fs::remove_all(d, rm);
        if (rm)
          std::fprintf(stderr,
                       "%s: warning: --secure: cannot remove %s, left by a run that is "
                       "gone: %s\n",
                       kCmd, d.c_str(), rm.message().c_str());
      }
      ::close(fd);
    }
  }

  // The lock is taken under another name and renamed into place: whenever kLock exists, its
  // run holds it (or is gone).
  bool lock() {
    const fs::path fresh = fs::path(dir_) / ".lock-new";
    lock_fd_ = ::open(fresh.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (lock_fd_ < 0 || ::flock(lock_fd_, LOCK_EX) != 0 ||
        ::rename(fresh.c_str(), (fs::path(dir_) / kLock).c_str()) != 0) {
      std::fprintf(stderr, "%s: --secure: the lock file in %s: %s\n", kCmd, dir_.c_str(),
                   std::strerror(errno));
      return false;
    }
    return true;
  }
  std::string dir_;
  int lock_fd_ = -1;
};

fs::path exe_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

// The loopback configuration: installed, <prefix>/bin/teleop →
// <prefix>/share/teleop/config/dds/loopback.xml; else the source tree's beside the build
// tree (build/bin/teleop → config/dds/loopback.xml); else where this was compiled from.
fs::path default_dds_config(const fs::path& bin, const char* file = "loopback.xml") {
  std::error_code ec;
  for (const fs::path& p : {bin / ".." / TELEOP_INSTALL_DATADIR / "config" / "dds" / file,
                            bin / ".." / ".." / "config" / "dds" / file,
                            fs::path(TELEOP_SOURCE_DIR) / "config" / "dds" / file}) {
    if (!p.empty() && fs::is_regular_file(p, ec)) return fs::weakly_canonical(p, ec);
  }
  return {};
}

int fresh_domain() {
  const auto t =
      static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  std::uint64_t x =
      t ^ (static_cast<std::uint64_t>(getpid()) << 32) ^ static_cast<std::uint64_t>(realtime_ns());
  x ^= x >> 33;  // splitmix-style finalizer: nearby pids and times spread over the range
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  return 1 + static_cast<int>(x % 230);
}

// --- configuration: the scenario exactly as the three programs will see it ---------------
// 0, or the exit code with the reason on stderr.
int load_run_scenario(const RunOptions& o, config::Scenario& s) {
  load_plugins(o.plugins);
  if (!o.controller.empty()) {
    const config::Registry& registry = config::Registry::global();
    if (!registry.controller(o.controller)) {
      std::cerr << kCmd << ": --controller: expected one of "
                << config::Registry::quoted(registry.controller_names()) << "; got '"
                << o.controller << "'\n";
      return kExitUsage;
    }
  }
  if (!o.cpus.empty()) {
    try {
      (void)runtime::parse_cpu_list(o.cpus);  // the programs apply it; the form is checked here
    } catch (const InputError& e) {
      std::cerr << kCmd << ": --cpus " << o.cpus << ": " << e.what() << "\n";
      return kExitUsage;
    }
  }
  try {
    s = config::load_scenario(o.config, scenario_overrides(o));
  } catch (const config::ConfigError& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return kExitUsage;
  }
  return 0;
}

// The programs of the run next to this executable (teleop-device when a side's device is
// external): 0, or 1 when one is missing.
int check_programs(const fs::path& bin, const config::Scenario& s) {
  const bool devices = s.device.leader_external || s.device.follower_external;
  for (const char* role : {"leader", "follower", "channel", "device"}) {
    if (std::string(role) == "device" && !devices) continue;
    const fs::path p = bin / (std::string("teleop-") + role);
    if (::access(p.c_str(), X_OK) != 0) {
      std::cerr << kCmd << ": " << p.string()
                << " not found or not executable (teleop run "
                   "starts the programs built next to teleop)\n";
      return 1;
    }
  }
  return 0;
}

// DDS configuration: --dds-config, else the caller's CYCLONEDDS_URI, else loopback.xml; set
// as CYCLONEDDS_URI for the programs. 0, or kExitUsage.
int set_cyclone_config(const RunOptions& o, const fs::path& bin, std::string& uri) {
  if (!o.dds_config.empty()) {
    std::error_code ec;
    if (!fs::is_regular_file(o.dds_config, ec)) {
      std::cerr << kCmd << ": --dds-config " << o.dds_config << ": no such file\n";
      return kExitUsage;
    }
    uri = "file://" + fs::absolute(o.dds_config).lexically_normal().string();
  } else if (const char* env = std::getenv("CYCLONEDDS_URI"); env != nullptr && *env != '\0') {
    uri = env;
  } else {
    const fs::path loopback = default_dds_config(bin);
    if (loopback.empty()) {
      std::cerr << kCmd << ": config/dds/loopback.xml not found beside " << bin.string()
                << " nor in " << TELEOP_SOURCE_DIR
                << "; pass --dds-config FILE or set CYCLONEDDS_URI\n";
      return kExitUsage;
    }
    uri = "file://" + loopback.string();
  }
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  return 0;
}

// Fast DDS's profile file: --fastdds-config, else the caller's TELEOP_FASTDDS_PROFILES, else
// config/dds/fastdds-loopback.xml. 0, or kExitUsage.
int set_fastdds_config(const RunOptions& o, const fs::path& bin, bool any_fastdds) {
  if (!o.fastdds_config.empty()) {
    std::error_code ec;
    if (!fs::is_regular_file(o.fastdds_config, ec)) {
      std::cerr << kCmd << ": --fastdds-config " << o.fastdds_config << ": no such file\n";
      return kExitUsage;
    }
    ::setenv(transport::kFastDdsProfilesEnv,
             fs::absolute(o.fastdds_config).lexically_normal().string().c_str(), 1);
  } else if (any_fastdds && transport::transport_config(transport::kFastDds).empty()) {
    const fs::path p = default_dds_config(bin, "fastdds-loopback.xml");
    if (p.empty()) {
      std::cerr << kCmd << ": config/dds/fastdds-loopback.xml not found beside " << bin.string()
                << "; pass --fastdds-config FILE or set " << transport::kFastDdsProfilesEnv << "\n";
      return kExitUsage;
    }
    ::setenv(transport::kFastDdsProfilesEnv, p.string().c_str(), 1);
  }
  if (any_fastdds) {
    const std::string problem = transport::transport_environment_problem(transport::kFastDds);
    if (!problem.empty()) {
      std::cerr << kCmd << ": --transport: " << problem << "\n";
      return kExitUsage;
    }
  }
  return 0;
}

// Transports: one per program (docs/transport.md), each built into this teleop. 0, or
// kExitUsage.
int resolve_transports(const RunOptions& o, const fs::path& bin,
                       std::map<std::string, std::string>& transports, bool& any_fastdds) {
  try {
    transports = parse_transport_spec(o.transport);
  } catch (const std::invalid_argument& e) {
    std::cerr << kCmd << ": --transport: " << e.what() << "\n";
    return kExitUsage;
  }
  any_fastdds = false;
  for (const auto& [role, t] : transports) {
    if (!transport::transport_built(t)) {
      std::cerr << kCmd << ": --transport " << role << "=" << t
                << ": not in this build (configure with -DTELEOP_WITH_FASTDDS=ON)\n";
      return kExitUsage;
    }
    any_fastdds = any_fastdds || t == transport::kFastDds;
  }
  return set_fastdds_config(o, bin, any_fastdds);
}

// DDS Security: --secure makes a PKI for this run, --security DIR names one, else the
// config's security.dir; the programs get the directory and check their credentials.
// 0, or the exit code.
int resolve_security(const RunOptions& o, const config::Scenario& s,
                     const std::map<std::string, std::string>& transports, ThrowAwayPki& throwaway,
                     std::string& security_dir) {
  if (o.secure && !o.security.empty()) {
    std::cerr << kCmd << ": --secure and --security DIR exclude each other\n";
    return kExitUsage;
  }
  security_dir = o.security.empty() ? s.security.dir : o.security;
  // DDS Security across vendors fails in the handshake whenever Fast DDS 2.9 starts it (a
  // DH+MODP-2048-256 public key as raw bytes, where Cyclone 0.10 reads an ASN.1 integer), and
  // which side starts depends on the certificates' subject names: refused for the whole run
  // rather than leaving some pairs of programs deaf to each other (docs/security.md,
  // "Interoperability"; measured by SecureCrossVendor.SecureHandshake*).
  const auto& t = transports;
  bool one_vendor = t.at("leader") == t.at("channel") && t.at("channel") == t.at("follower");
  for (const auto& [role, name] : t) one_vendor = one_vendor && name == t.at("channel");
  if ((o.secure || !security_dir.empty()) && !one_vendor) {
    std::cerr << kCmd << ": --transport " << o.transport
              << ": DDS Security needs the three programs on one vendor: between Fast DDS 2.9 "
                 "and Cyclone DDS 0.10 the secure handshake fails whenever Fast DDS starts it "
                 "(Cyclone: \"Begin handshake reply failed: Failed to convert octet sequence to "
                 "ASN1 integer\"); see docs/security.md, \"Interoperability\"\n";
    return kExitUsage;
  }
  if (o.secure) {
    if (!throwaway.make(o.pairs,
                        o.data_protection == "sign" ? security::DataProtection::kSign
                                                    : security::DataProtection::kEncrypt,
                        s.device.ros_namespace))
      return 1;
    security_dir = throwaway.dir();
  }
  return 0;
}

// A previous run's files in DIR must not pass for this run's if a program fails early; the
// scenario the programs load is written beside their logs. 0, or 1.
int prepare_out(const RunLayout& layout, const config::Scenario& s, bool record) {
  std::error_code ec;
  for (const fs::path& f : layout.stale_files(s.controller_type, record))
    if (!fs::is_directory(f, ec)) fs::remove(f, ec);
  try {
    for (const fs::path& f : layout.scenario_files()) io::write_json(f.string(), s.json);
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}

void print_banner(const RunOptions& o, const config::Scenario& s, const RunLayout& layout,
                  const RunContext& ctx, const std::string& uri, bool any_fastdds) {
  const std::string transport_note =
      "transport leader=" + ctx.transports.at("leader") +
      " channel=" + ctx.transports.at("channel") + " follower=" + ctx.transports.at("follower") +
      (any_fastdds ? " (Fast DDS profile " + transport::transport_config(transport::kFastDds) + ")"
                   : "");
  const std::string security_note =
      ctx.security_dir.empty()
          ? ""
          : (o.secure ? ", DDS Security (throw-away PKI in " : ", DDS Security (PKI in ") +
                ctx.security_dir + ")";
  std::fprintf(stderr,
               "%s: %s, %s, %.1f s, %d pair(s); DDS domain %d, %s%s; %s; logs and results in "
               "%s\n",
               kCmd, s.name.c_str(), s.controller_type.c_str(), s.duration, o.pairs, ctx.domain,
               uri.c_str(), security_note.c_str(), transport_note.c_str(),
               layout.out.string().c_str());
  if (o.record)
    std::fprintf(stderr, "%s: recording to %s (teleop record, its output in %s)\n", kCmd,
                 layout.recording().string().c_str(),
                 (layout.out / "recorder.log").string().c_str());
}

// --- launch, wait, results -----------------------------------------------------------------
// --record's outcome: the recorder's own "wrote FILE: N messages ..." line, or that the
// recording stopped early (which ends nothing: the run's exit code is the programs').
void report_recording(const Child& rec, const RunLayout& layout) {
  const fs::path file = layout.recording();
  if (rec.pid < 0 || rec.failed()) {
    std::fprintf(stderr,
                 "%s: warning: the recording stopped early (%s %s); %s is incomplete or "
                 "missing, see %s\n",
                 kCmd, rec.label(0).c_str(), rec.pid < 0 ? "did not start" : rec.how().c_str(),
                 file.string().c_str(), rec.spec.log.string().c_str());
    return;
  }
  std::ifstream in(rec.spec.log);
  std::string line, wrote;
  const std::string tag = "teleop record: wrote ";
  while (std::getline(in, line))
    if (line.rfind(tag, 0) == 0) wrote = line.substr(tag.size());
  std::printf("wrote %s\n", wrote.empty() ? file.string().c_str() : wrote.c_str());
}

int run_group(const RunOptions& o, const RunPlan& plan, StatusWatch& watch) {
  const config::Scenario& s = plan.scenario;
  const std::int64_t start_at = plan.context.start_at_ns;
  ProcessGroup group;
  group.launch(plan.processes);
  ProgressLines lines(watch, o.pairs, start_at, s.duration, realtime_ns() + 1'000'000'000);
  const WaitOutcome w = group.wait(start_at + static_cast<std::int64_t>(s.duration * 1e9), o.quiet,
                                   [&](std::int64_t now, bool stopping, bool endpoints_running) {
                                     if (!o.quiet) lines.tick(now, stopping, endpoints_running);
                                   });
  // The real run time: from t = 0 until the last endpoint exited (the channel then still
  // releases what it holds, up to the largest delay).
  const std::int64_t done = w.endpoints_done_ns != 0 ? w.endpoints_done_ns : realtime_ns();
  const double wall = std::max(0.0, static_cast<double>(done - start_at) * 1e-9);
  watch.close();
  count_run_signals(false);

  int code = group.report(group.launch_failed() || w.timed_out, o.pairs);
  const bool merged_all = write_run_outputs(plan, o.quiet, wall);
  if (const Child* rec = group.find("recorder")) report_recording(*rec, plan.layout);
  // Stopped by the user: 130, also when the programs were stopped before they wrote a log
  // (a Ctrl-C within their start-up) and so there are no results.
  if (code == 0 && w.user_stop) {
    std::fprintf(stderr, "%s: interrupted; %s\n", kCmd,
                 merged_all ? "partial results written" : "no complete results");
    code = kExitInterrupted;
  }
  if (code == 0 && !merged_all) code = 1;
  return code;
}

int run_distributed(const RunOptions& o) {
  // Ctrl-C is counted from here on: before the launch it ends the run with nothing started,
  // after it it stops the programs; either way the exit code is 130.
  count_run_signals(true);
  config::Scenario s;
  if (const int rc = load_run_scenario(o, s)) return rc;
  const RunLayout layout = run_layout(o, s);
  try {
    for (const fs::path& d : layout.pair_dirs) fs::create_directories(d);
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": --out " << layout.out.string() << ": " << e.what() << "\n";
    return kExitUsage;
  }
  RunContext ctx;
  ctx.bin = exe_dir();
  if (const int rc = check_programs(ctx.bin, s)) return rc;
  std::string uri;
  if (const int rc = set_cyclone_config(o, ctx.bin, uri)) return rc;
  ctx.domain = o.domain >= 0 ? o.domain : fresh_domain();
  bool any_fastdds = false;
  if (const int rc = resolve_transports(o, ctx.bin, ctx.transports, any_fastdds)) return rc;
  ThrowAwayPki throwaway;
  if (const int rc = resolve_security(o, s, ctx.transports, throwaway, ctx.security_dir)) return rc;
  if (const int rc = prepare_out(layout, s, o.record)) return rc;
  if (!o.quiet) print_banner(o, s, layout, ctx, uri, any_fastdds);

  StatusWatch watch(ctx.transports.at("channel"), ctx.security_dir, ctx.domain,
                    s.runtime.history_depth);
  if (run_signals_seen() > 0) {
    std::fprintf(stderr, "%s: interrupted before the programs were started\n", kCmd);
    return kExitInterrupted;
  }
  ctx.start_at_ns = realtime_ns() + (any_fastdds ? kStartDelayFastDdsNs : kStartDelayNs);
  const RunPlan plan = make_run_plan(o, s, ctx);
  return run_group(o, plan, watch);
}

}  // namespace

Action add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  app.add_option("config", o->config, "scenario JSON, e.g. config/paper.json")->required();
  app.add_option("--controller", o->controller,
                 "p_d, pd_d, pd_d_gamma, pd_d_e, afpd_d or a plugin's type (default: the "
                 "config's controller.type)");
  app.add_option("--duration", o->duration, "run time in s (overrides the config)")
      ->check(CLI::PositiveNumber);
  app.add_option("--set", o->sets,
                 "override a config field: path=value, JSON value syntax, passed on to the "
                 "three programs, e.g. --set delay.forward=@config/profiles/lte.json")
      ->type_name("K=V");
  app.add_option("--out", o->out, "output directory (default: out/<scenario name>-run)");
  app.add_option("--domain", o->domain,
                 "DDS domain id (default: a fresh one in 1..230 for every run)")
      ->check(CLI::Range(0, 230));
  app.add_option("--pairs", o->pairs,
                 "leader/follower pairs through the one channel (ids 0..N-1; each pair's "
                 "files under DIR/pair-<P>/ when N > 1)")
      ->check(CLI::Range(1, 64));
  app.add_option("--dds-config", o->dds_config,
                 "Cyclone DDS configuration file (default: $CYCLONEDDS_URI if set, else "
                 "config/dds/loopback.xml)");
  app.add_option("--transport", o->transport,
                 "DDS implementation: cyclonedds (default) or fastdds for all three programs, or "
                 "per program, e.g. leader=fastdds,channel=cyclonedds,follower=fastdds (a program "
                 "not named: cyclonedds; docs/transport.md)");
  app.add_option("--fastdds-config", o->fastdds_config,
                 "Fast DDS XML profile file (default: $TELEOP_FASTDDS_PROFILES if set, else "
                 "config/dds/fastdds-loopback.xml)");
  app.add_option("--cpus", o->cpus,
                 "CPUs the three programs run on, as taskset -c takes them (e.g. 0: a pair's "
                 "whole chain on one CPU, so that no sample has to wake a thread on another, "
                 "idle CPU; default: all)")
      ->type_name("LIST");
  app.add_option("--rx-priority", o->rx_priority,
                 "SCHED_FIFO priority of the programs' DDS receive threads (default: their "
                 "loops' priority, 80); with --cpus 0, 81 gives the lowest latency")
      ->check(CLI::Range(0, 99));
  add_plugin_option(app, o->plugins);
  app.add_flag("--secure", o->secure,
               "DDS Security with a throw-away PKI made for this run (teleop pki init in a "
               "private temporary directory, removed afterwards; docs/security.md)");
  app.add_option("--security", o->security,
                 "DDS Security with the PKI in DIR (teleop pki init), passed on to the "
                 "programs; default: the config's security.dir")
      ->type_name("DIR");
  app.add_option("--data-protection", o->data_protection,
                 "with --secure: encrypt (default, the policy) or sign the state samples' "
                 "payload (to measure what encryption costs)")
      ->check(CLI::IsMember({"encrypt", "sign"}));
  app.add_flag("--record", o->record,
               "also record every topic to DIR/run.mcap with `teleop record` (MCAP, ros2 "
               "profile; docs/recording.md); its output in DIR/recorder.log. A recording that "
               "fails stops alone: the run goes on");
  app.add_option("--recorder-priority", o->recorder_priority,
                 "with --record: the recorder's SCHED_FIFO priority, every thread (default 10: "
                 "below the programs' loops at 80, above normal work, so that a loaded machine "
                 "does not starve it of samples); 0 = normal scheduling")
      ->check(CLI::Range(0, 99));
  app.add_option("--device", o->device,
                 "run these sides' devices outside their endpoints: teleop-device beside "
                 "teleop-leader/teleop-follower --device external, over the device boundary's "
                 "ROS 2 topics (docs/devices.md); default: the config's device keys")
      ->check(CLI::IsMember({"leader", "follower", "both"}));
  app.add_flag("--quiet", o->quiet, "no progress output");
  app.footer(
      "Starts teleop-leader, teleop-follower and teleop-channel (next to this executable) on "
      "this machine, t = 0 two seconds after launch. Each program's output goes to "
      "DIR/<role>.log. Ctrl-C stops them cleanly and still writes the results. Output: "
      "DIR/<controller>.csv (the `teleop sim` columns), DIR/summary.json (the `teleop sim` "
      "schema plus \"runtime\"), DIR/scenario.json; `teleop report DIR` draws the figures.\n"
      "Exit: 0 done, 1 a program failed, 2 bad configuration, 3 DDS failure, 130 interrupted.");
  return [o] { return run_distributed(*o); };
}

}  // namespace teleop::tools
