// `teleop run`: the distributed run on this machine (docs/system.md, "Processes"; issue 3,
// item 6). Starts teleop-leader, teleop-follower and teleop-channel next to this executable
// on a fresh DDS domain with the loopback configuration and one --start-at, watches them
// through teleop/status, stops them on Ctrl-C, and then turns their logs into the
// `teleop sim` outputs (runtime/run_logs.hpp): <controller>.csv, summary.json (with the
// "runtime" counters), scenario.json. `teleop report DIR` works on the result.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "commands.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/runtime/run_logs.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/transport/dds_state_link.hpp"
#include "teleop/transport/transport.hpp"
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
using teleop::kExitDds;
using runtime::realtime_ns;

constexpr const char* kCmd = "teleop run";
// Between launching the programs and t = 0: process start and DDS discovery on loopback
// take well under a second; the rest is margin for a loaded 2-core machine.
constexpr std::int64_t kStartDelayNs = 2'000'000'000;
// With a Fast DDS program in the run: discovery across vendors took about 1 s here (Cyclone
// with Cyclone 5-9 ms; docs/transport.md), so one more second of margin.
constexpr std::int64_t kStartDelayFastDdsNs = 3'000'000'000;
// How long the programs may take beyond start + duration before they are told to stop
// (the match timeout of the programs is 10 s), and how long after SIGINT before SIGKILL.
constexpr double kOverrunGraceS = 20.0;
constexpr double kKillGraceS = 10.0;

std::atomic<int> g_signals{0};
extern "C" void on_run_signal(int) { g_signals.fetch_add(1); }

// SIGINT and SIGTERM counted by on_run_signal (on), or their default action again (off).
void count_run_signals(bool on) {
  struct sigaction sa {};
  sa.sa_handler = on ? on_run_signal : SIG_DFL;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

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
  std::string fastdds_config;            // --fastdds-config: the Fast DDS XML profile file
  std::string transport = "cyclonedds";  // --transport: one name, or role=name,...
  std::string cpus;      // --cpus, passed on to the three programs
  int rx_priority = -1;  // --rx-priority, passed on; -1 = the programs' default
  std::string security;  // --security DIR: an existing PKI, passed on
  bool secure = false;   // --secure: a throw-away PKI for this run
  std::string data_protection = "encrypt";  // --secure's governance: encrypt | sign
  bool quiet = false;
};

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
  bool make(int pairs, security::DataProtection data) {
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

struct Child {
  std::string role;  // "leader", "follower", "channel"
  std::uint32_t pair = 0;
  fs::path log;
  pid_t pid = -1;
  bool running = false;
  int status = 0;              // waitpid status once exited
  bool kill_sent = false;      // we sent SIGKILL
  bool stopped_by_us = false;  // ended by our SIGINT/SIGKILL before handling it

  std::string label(int pairs) const {
    std::string s = "teleop-" + role;
    if (role != "channel" && pairs > 1) s += " (pair " + std::to_string(pair) + ")";
    return s;
  }
  bool failed() const { return !running && !(WIFEXITED(status) && WEXITSTATUS(status) == 0); }
  std::string how() const {
    if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status))
      return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
             strsignal(WTERMSIG(status)) + ")";
    return "ended";
  }
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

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

std::string tail_of(const fs::path& p, size_t lines) {
  std::ifstream in(p);
  if (!in) return "    (no log: " + p.string() + ")\n";
  std::deque<std::string> last;
  std::string line;
  while (std::getline(in, line)) {
    last.push_back(line);
    if (last.size() > lines) last.pop_front();
  }
  if (last.empty()) return "    (" + p.string() + " is empty)\n";
  std::string s;
  for (const auto& l : last) s += "    " + l + "\n";
  return s;
}

// fork + execv with stdout and stderr to the log. Everything the child needs is prepared
// here, before the fork: between fork and exec only async-signal-safe calls.
bool spawn(Child& c, const fs::path& program, const std::vector<std::string>& args) {
  std::vector<std::string> argv_s;
  argv_s.push_back(program.string());
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd = ::open(c.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    std::fprintf(stderr, "%s: %s: %s\n", kCmd, c.log.c_str(), std::strerror(errno));
    return false;
  }
  const int null_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const pid_t parent = getpid();
  // SIGINT and SIGTERM blocked across fork: the child sets their default action before it
  // unblocks them, so a stop sent to it before its exec ends it (with our handler it would
  // only count the signal and exec the program, which then ran its whole course); one sent
  // to us meanwhile is delivered once they are unblocked.
  sigset_t stop_signals, before;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigprocmask(SIG_BLOCK, &stop_signals, &before);
  const pid_t pid = fork();
  if (pid != 0) sigprocmask(SIG_SETMASK, &before, nullptr);
  if (pid < 0) {
    std::fprintf(stderr, "%s: fork: %s\n", kCmd, std::strerror(errno));
    ::close(log_fd);
    if (null_fd >= 0) ::close(null_fd);
    return false;
  }
  if (pid == 0) {
    // Own process group: a Ctrl-C in the terminal reaches `teleop run` only, which
    // forwards it once. If `teleop run` dies, the programs are told to stop.
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    dup2(log_fd, STDOUT_FILENO);
    dup2(log_fd, STDERR_FILENO);
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(SIGINT, &dfl, nullptr);
    sigaction(SIGTERM, &dfl, nullptr);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execv(argv[0], argv.data());
    const char msg[] = "teleop run: execv failed\n";
    (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
    _exit(127);
  }
  ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  c.pid = pid;
  c.running = true;
  return true;
}

// The newest teleop/status report of each (role, pair), as received.
class StatusBoard {
 public:
  void update(const transport::StatusReport& r) {
    std::lock_guard<std::mutex> lock(mu_);
    Entry& e = latest_[{r.role, r.pair}];
    e.report = r;
    e.received_ns = realtime_ns();
  }
  bool get(const std::string& role, std::uint32_t pair, transport::StatusReport& out,
           double& age_s) const {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = latest_.find({role, pair});
    if (it == latest_.end()) return false;
    out = it->second.report;
    age_s = static_cast<double>(realtime_ns() - it->second.received_ns) * 1e-9;
    return true;
  }
  bool any(const std::string& role) const {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [key, e] : latest_)
      if (key.first == role) return true;
    return false;
  }

 private:
  struct Entry {
    transport::StatusReport report;
    std::int64_t received_ns = 0;
  };
  mutable std::mutex mu_;
  std::map<std::pair<std::string, std::uint32_t>, Entry> latest_;
};

// One progress line per pair: run time, each side's mode, measured delay and coupling,
// and the follower's tracking error ‖q_l^d − q_f‖.
void print_progress(const StatusBoard& board, int pairs, double run_time, double duration,
                    bool have_bus) {
  if (run_time < 0) {
    std::fprintf(stderr, "%s: starting in %.1f s (DDS discovery)\n", kCmd, -run_time);
    return;
  }
  if (!have_bus) {
    std::fprintf(stderr, "%s: t = %5.1f / %.1f s (no status: the DDS participant failed)\n", kCmd,
                 run_time, duration);
    return;
  }
  for (int p = 0; p < pairs; ++p) {
    std::string line = fmt("t = %5.1f", run_time) + fmt(" / %.1f s", duration);
    if (pairs > 1) line = "pair " + std::to_string(p) + ": " + line;
    double err = -1.0;
    for (const char* role : {"leader", "follower"}) {
      transport::StatusReport r;
      double age = 0.0;
      line += std::string("  ") + role + " ";
      if (!board.get(role, static_cast<std::uint32_t>(p), r, age)) {
        line += "(no status yet)";
        continue;
      }
      line += transport::wire_mode_name(r.mode);
      if (age > 1.0) line += fmt(" (silent %.1f s)", age);
      line += fmt(" d=%.1f ms", r.measured_delay_s * 1e3) + fmt(" c=%.2f", r.coupling);
      if (std::string(role) == "follower") err = r.tracking_error;
    }
    if (err >= 0) line += fmt("  error %.4f rad", err);
    if (!board.any("channel")) line += "  channel (no status yet)";
    std::fprintf(stderr, "%s: %s\n", kCmd, line.c_str());
  }
}

}  // namespace

// --transport of teleop run: "cyclonedds", "fastdds" (every program), or a comma-separated
// list of role=name for leader, channel and follower (a role not named: cyclonedds).
// Throws std::invalid_argument with the reason.
std::map<std::string, std::string> parse_transport_spec(const std::string& spec) {
  const std::vector<std::string> names = transport::transport_names();
  const auto known = [&](const std::string& n) {
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  std::map<std::string, std::string> m{{"leader", transport::kCycloneDds},
                                       {"channel", transport::kCycloneDds},
                                       {"follower", transport::kCycloneDds}};
  if (spec.find('=') == std::string::npos) {
    if (!known(spec))
      throw std::invalid_argument("expected cyclonedds, fastdds or role=name,...; got '" + spec +
                                  "'");
    for (auto& [role, t] : m) t = spec;
    return m;
  }
  std::map<std::string, bool> seen;
  std::size_t from = 0;
  while (from <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', from), spec.size());
    const std::string item = spec.substr(from, comma - from);
    const std::size_t eq = item.find('=');
    const std::string role = eq == std::string::npos ? item : item.substr(0, eq);
    const std::string name = eq == std::string::npos ? "" : item.substr(eq + 1);
    if (m.count(role) == 0)
      throw std::invalid_argument("'" + item + "': the role must be leader, channel or follower");
    if (seen[role]) throw std::invalid_argument("'" + role + "' given twice");
    seen[role] = true;
    if (!known(name))
      throw std::invalid_argument("'" + item + "': expected " + role + "=cyclonedds or " + role +
                                  "=fastdds");
    m[role] = name;
    from = comma + 1;
  }
  return m;
}

namespace {

// What went wrong with the programs, on stderr, and the exit code it makes (0 if nothing):
// the first failure's own code where it is a usage or DDS error, else 1.
int report_children(const std::vector<Child>& children, const Child* failure, bool not_run,
                    int pairs) {
  int code = 0;
  if (failure != nullptr) {
    std::fprintf(stderr, "%s: %s %s; last lines of %s:\n%s", kCmd, failure->label(pairs).c_str(),
                 failure->how().c_str(), failure->log.string().c_str(),
                 tail_of(failure->log, 15).c_str());
    for (const Child& c : children)
      if (&c != failure && c.failed() && !c.stopped_by_us)
        std::fprintf(stderr, "%s: %s %s too (see %s)\n", kCmd, c.label(pairs).c_str(),
                     c.how().c_str(), c.log.string().c_str());
    const int rc = WIFEXITED(failure->status) ? WEXITSTATUS(failure->status) : 1;
    code = rc == kExitUsage ? kExitUsage : rc == kExitDds ? kExitDds : 1;
  } else if (not_run) {
    code = 1;
  }
  for (const Child& c : children)
    if (c.kill_sent)
      std::fprintf(stderr, "%s: %s had to be killed; its log may be incomplete\n", kCmd,
                   c.label(pairs).c_str());
  return code;
}

int run_distributed(const RunOptions& o) {
  // Ctrl-C is counted from here on: before the launch it ends the run with nothing started,
  // after it it stops the programs; either way the exit code is 130.
  count_run_signals(true);
  // --- configuration: the scenario exactly as the three programs will see it -------------
  std::vector<std::string> sets = o.sets;
  if (!load_plugins(kCmd, o.plugins)) return kExitUsage;
  if (!o.controller.empty()) {
    const config::Registry& registry = config::Registry::global();
    if (!registry.controller(o.controller)) {
      std::cerr << kCmd << ": --controller: expected one of "
                << config::Registry::quoted(registry.controller_names()) << "; got '"
                << o.controller << "'\n";
      return kExitUsage;
    }
    sets.push_back("controller.type=" + o.controller);
  }
  if (o.duration > 0) sets.push_back(fmt("duration=%.17g", o.duration));
  if (!o.cpus.empty()) {
    try {
      (void)runtime::parse_cpu_list(o.cpus);  // the programs apply it; the form is checked here
    } catch (const std::invalid_argument& e) {
      std::cerr << kCmd << ": --cpus " << o.cpus << ": " << e.what() << "\n";
      return kExitUsage;
    }
  }
  config::Scenario s;
  try {
    s = config::load_scenario(o.config, sets);
  } catch (const config::ConfigError& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return kExitUsage;
  }
  const std::string controller = s.controller_type;
  const fs::path out = o.out.empty() ? fs::path("out") / (s.name + "-run") : fs::path(o.out);
  auto pair_dir = [&](int p) { return o.pairs > 1 ? out / ("pair-" + std::to_string(p)) : out; };
  try {
    for (int p = 0; p < o.pairs; ++p) fs::create_directories(pair_dir(p));
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": --out " << out.string() << ": " << e.what() << "\n";
    return kExitUsage;
  }

  const fs::path bin = exe_dir();
  std::map<std::string, fs::path> programs;
  for (const char* role : {"leader", "follower", "channel"}) {
    const fs::path p = bin / (std::string("teleop-") + role);
    if (::access(p.c_str(), X_OK) != 0) {
      std::cerr << kCmd << ": " << p.string()
                << " not found or not executable (teleop run "
                   "starts the programs built next to teleop)\n";
      return 1;
    }
    programs[role] = p;
  }

  // DDS configuration: --dds-config, else the caller's CYCLONEDDS_URI, else loopback.xml.
  std::string uri;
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
  const int domain = o.domain >= 0 ? o.domain : fresh_domain();

  // Transports: one per program (docs/transport.md). Fast DDS's profile file: --fastdds-config,
  // else the caller's TELEOP_FASTDDS_PROFILES, else config/dds/fastdds-loopback.xml.
  std::map<std::string, std::string> transports;
  try {
    transports = parse_transport_spec(o.transport);
  } catch (const std::invalid_argument& e) {
    std::cerr << kCmd << ": --transport: " << e.what() << "\n";
    return kExitUsage;
  }
  bool any_fastdds = false;
  for (const auto& [role, t] : transports) {
    if (!transport::transport_built(t)) {
      std::cerr << kCmd << ": --transport " << role << "=" << t
                << ": not in this build (configure with -DTELEOP_WITH_FASTDDS=ON)\n";
      return kExitUsage;
    }
    any_fastdds = any_fastdds || t == transport::kFastDds;
  }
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
  const std::string transport_note =
      "transport leader=" + transports["leader"] + " channel=" + transports["channel"] +
      " follower=" + transports["follower"] +
      (any_fastdds ? " (Fast DDS profile " + transport::transport_config(transport::kFastDds) + ")"
                   : "");

  // DDS Security: --secure makes a PKI for this run, --security DIR names one, else the
  // config's security.dir; the programs get the directory and check their credentials.
  if (o.secure && !o.security.empty()) {
    std::cerr << kCmd << ": --secure and --security DIR exclude each other\n";
    return kExitUsage;
  }
  std::string security_dir = o.security.empty() ? s.security.dir : o.security;
  // DDS Security across vendors fails in the handshake whenever Fast DDS 2.9 starts it (a
  // DH+MODP-2048-256 public key as raw bytes, where Cyclone 0.10 reads an ASN.1 integer), and
  // which side starts depends on the certificates' subject names: refused for the whole run
  // rather than leaving some pairs of programs deaf to each other (docs/security.md,
  // "Interoperability"; measured by SecureCrossVendor.SecureHandshake*).
  if ((o.secure || !security_dir.empty()) && !(transports["leader"] == transports["channel"] &&
                                               transports["channel"] == transports["follower"])) {
    std::cerr << kCmd << ": --transport " << o.transport
              << ": DDS Security needs the three programs on one vendor: between Fast DDS 2.9 "
                 "and Cyclone DDS 0.10 the secure handshake fails whenever Fast DDS starts it "
                 "(Cyclone: \"Begin handshake reply failed: Failed to convert octet sequence to "
                 "ASN1 integer\"); see docs/security.md, \"Interoperability\"\n";
    return kExitUsage;
  }
  ThrowAwayPki throwaway;
  if (o.secure) {
    if (!throwaway.make(o.pairs, o.data_protection == "sign" ? security::DataProtection::kSign
                                                             : security::DataProtection::kEncrypt))
      return 1;
    security_dir = throwaway.dir();
  }
  const std::string security_note =
      security_dir.empty()
          ? ""
          : (o.secure ? ", DDS Security (throw-away PKI in " : ", DDS Security (PKI in ") +
                security_dir + ")";

  // A previous run's files in DIR must not pass for this run's if a program fails early.
  {
    std::error_code ec;
    for (int p = 0; p < o.pairs; ++p)
      for (const char* f : {"leader.csv", "follower.csv", "leader.json", "follower.json",
                            "summary.json", "scenario.json"})
        fs::remove(pair_dir(p) / f, ec);
    for (const char* f : {"channel.csv", "channel.json", "summary.json"}) fs::remove(out / f, ec);
    for (int p = 0; p < o.pairs; ++p) fs::remove(pair_dir(p) / (controller + ".csv"), ec);
  }
  try {
    io::write_json((out / "scenario.json").string(), s.json);
    for (int p = 0; o.pairs > 1 && p < o.pairs; ++p)
      io::write_json((pair_dir(p) / "scenario.json").string(), s.json);
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": " << e.what() << "\n";
    return 1;
  }

  if (!o.quiet)
    std::fprintf(stderr,
                 "%s: %s, %s, %.1f s, %d pair(s); DDS domain %d, %s%s; %s; logs and results in "
                 "%s\n",
                 kCmd, s.name.c_str(), controller.c_str(), s.duration, o.pairs, domain, uri.c_str(),
                 security_note.c_str(), transport_note.c_str(), out.string().c_str());

  // --- watch: our own participant on the run's domain, teleop/status only ----------------
  // With security, as the identity "monitor", which may read teleop/status and nothing else.
  StatusBoard board;
  std::unique_ptr<transport::Bus> bus;
  std::unique_ptr<transport::Subscription> status_sub;
  try {
    // The channel's transport: every program talks to it, whatever the mix.
    bus = runtime::make_program_bus(kCmd, transports["channel"], security_dir, domain,
                                    s.runtime.history_depth, security::kMonitorIdentity,
                                    security::monitor_access());
    if (bus)
      status_sub =
          bus->status_reader([&board](const transport::StatusReport& r) { board.update(r); });
  } catch (const std::exception& e) {
    std::cerr << kCmd << ": warning: no progress lines, the status reader failed: " << e.what()
              << "\n";
    status_sub.reset();
    bus.reset();
  }
  if (!bus) std::cerr << kCmd << ": warning: no progress lines (no status reader)\n";

  // --- launch ----------------------------------------------------------------------------
  if (g_signals.load() > 0) {
    std::fprintf(stderr, "%s: interrupted before the programs were started\n", kCmd);
    return kExitInterrupted;
  }
  const std::int64_t start_at =
      realtime_ns() + (any_fastdds ? kStartDelayFastDdsNs : kStartDelayNs);
  std::vector<std::string> common{"--config", o.config};
  // The programs load the same plugins (absolute: they may run elsewhere than here).
  for (const std::string& p : o.plugins)
    common.insert(common.end(), {"--plugin", fs::absolute(p).lexically_normal().string()});
  for (const std::string& kv : sets) {
    if (kv.rfind("duration=", 0) == 0) continue;  // passed as --duration
    common.push_back("--set");
    common.push_back(kv);
  }
  common.insert(common.end(),
                {"--domain", std::to_string(domain), "--start-at", std::to_string(start_at),
                 "--duration", fmt("%.17g", s.duration), "--quiet"});
  if (!o.cpus.empty()) common.insert(common.end(), {"--cpus", o.cpus});
  if (o.rx_priority >= 0)
    common.insert(common.end(), {"--rx-priority", std::to_string(o.rx_priority)});
  if (!security_dir.empty()) common.insert(common.end(), {"--security", security_dir});
  std::vector<Child> children;
  auto log_name = [&](const std::string& role, int p) {
    return out / (o.pairs > 1 && role != "channel" ? role + "-" + std::to_string(p) + ".log"
                                                   : role + ".log");
  };
  {
    Child c;
    c.role = "channel";
    c.log = log_name("channel", 0);
    children.push_back(c);
  }
  for (int p = 0; p < o.pairs; ++p)
    for (const char* role : {"follower", "leader"}) {
      Child c;
      c.role = role;
      c.pair = static_cast<std::uint32_t>(p);
      c.log = log_name(role, p);
      children.push_back(c);
    }
  bool launch_failed = false;
  for (Child& c : children) {
    std::vector<std::string> args = common;
    args.insert(args.end(), {"--transport", transports[c.role]});
    if (c.role == "channel") {
      args.push_back("--out");
      args.push_back(out.string());
      for (int p = 0; p < o.pairs; ++p) args.insert(args.end(), {"--pair", std::to_string(p)});
    } else {
      args.insert(args.end(), {"--out", pair_dir(static_cast<int>(c.pair)).string(), "--pair",
                               std::to_string(c.pair)});
    }
    if (!spawn(c, programs[c.role], args)) {
      launch_failed = true;
      break;
    }
  }

  // --- wait --------------------------------------------------------------------------------
  const Child* failure = nullptr;
  int signals_seen = 0;
  std::int64_t stop_sent_ns = 0;  // when SIGINT was forwarded, 0 = not yet
  bool user_stop = false, timed_out = false;
  auto forward = [&](int sig) {
    for (Child& c : children)
      if (c.running) ::kill(c.pid, sig);
    if (sig == SIGKILL)
      for (Child& c : children) c.kill_sent = c.kill_sent || c.running;
  };
  auto stop_all = [&] {
    if (stop_sent_ns != 0) return;
    forward(SIGINT);
    stop_sent_ns = realtime_ns();
  };
  if (launch_failed) stop_all();
  const std::int64_t end_ns =
      start_at + static_cast<std::int64_t>((s.duration + kOverrunGraceS) * 1e9);
  std::int64_t next_print = realtime_ns() + 1'000'000'000;
  std::int64_t endpoints_done_ns = 0;  // when the last leader/follower exited
  bool said_waiting = false;
  for (;;) {
    bool any_running = false;
    for (Child& c : children) {
      if (!c.running) continue;
      int st = 0;
      const pid_t r = ::waitpid(c.pid, &st, WNOHANG);
      if (r == c.pid) {
        c.running = false;
        c.status = st;
        if (c.role != "channel") endpoints_done_ns = realtime_ns();
        // Our SIGINT can arrive before a program has installed its handler: that is our
        // stop, not its failure.
        c.stopped_by_us = stop_sent_ns != 0 && WIFSIGNALED(st) &&
                          (WTERMSIG(st) == SIGINT || (c.kill_sent && WTERMSIG(st) == SIGKILL));
        if (c.failed() && !c.stopped_by_us && failure == nullptr) failure = &c;
      } else {
        any_running = true;
      }
    }
    if (!any_running) break;
    if (failure != nullptr) stop_all();
    const int sig = g_signals.load();
    if (sig > signals_seen) {
      signals_seen = sig;
      if (stop_sent_ns == 0) {
        user_stop = true;
        if (!o.quiet)
          std::fprintf(stderr, "%s: stopping the programs (again to kill them)\n", kCmd);
        stop_all();
      } else if (sig >= 2) {
        std::fprintf(stderr, "%s: killing the programs\n", kCmd);
        forward(SIGKILL);
      }
    }
    const std::int64_t now = realtime_ns();
    if (stop_sent_ns == 0 && now > end_ns) {
      timed_out = true;
      std::fprintf(stderr,
                   "%s: the programs still run %.0f s after the end of the run; "
                   "stopping them\n",
                   kCmd, kOverrunGraceS);
      stop_all();
    }
    if (stop_sent_ns != 0 && now > stop_sent_ns + static_cast<std::int64_t>(kKillGraceS * 1e9)) {
      bool any_unkilled = false;
      for (const Child& c : children) any_unkilled = any_unkilled || (c.running && !c.kill_sent);
      if (any_unkilled) {
        std::fprintf(stderr,
                     "%s: the programs did not stop within %.0f s of SIGINT; killing "
                     "them\n",
                     kCmd, kKillGraceS);
        forward(SIGKILL);
      }
    }
    bool endpoints_running = false;
    for (const Child& c : children)
      endpoints_running = endpoints_running || (c.running && c.role != "channel");
    if (!o.quiet && now >= next_print && stop_sent_ns == 0) {
      if (endpoints_running) {
        print_progress(board, o.pairs, static_cast<double>(now - start_at) * 1e-9, s.duration,
                       status_sub != nullptr);
      } else if (!said_waiting) {
        std::fprintf(stderr, "%s: the endpoints are done; waiting for teleop-channel\n", kCmd);
        said_waiting = true;
      }
      next_print += 1'000'000'000;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // The real run time: from t = 0 until the last endpoint exited (the channel then still
  // releases what it holds, up to the largest delay).
  if (endpoints_done_ns == 0) endpoints_done_ns = realtime_ns();
  const double wall = std::max(0.0, static_cast<double>(endpoints_done_ns - start_at) * 1e-9);
  status_sub.reset();
  bus.reset();
  count_run_signals(false);

  int code = report_children(children, failure, launch_failed || timed_out, o.pairs);

  // --- results from what is on disk --------------------------------------------------------
  nlohmann::json pairs_summary = nlohmann::json::object();
  bool merged_all = true;
  for (int p = 0; p < o.pairs; ++p) {
    const fs::path dir = pair_dir(p);
    const std::string tag = o.pairs > 1 ? "pair " + std::to_string(p) + ": " : "";
    try {
      std::vector<std::string> warnings;
      const runtime::RunResults res = runtime::write_run_results(
          s, dir.string(), (out / "channel.json").string(), o.pairs > 1 ? p : -1, wall, warnings);
      for (const std::string& w : warnings)
        std::fprintf(stderr, "%s: warning: %s%s\n", kCmd, tag.c_str(), w.c_str());
      const io::ControllerSummary& cs = res.summary;
      pairs_summary[std::to_string(p)] = res.summary_json;
      if (o.pairs > 1) std::printf("pair %d (%s)\n", p, dir.string().c_str());
      print_run_result(s, controller, res.merged, res.runtime, wall);
      if (cs.interrupted && !o.quiet)
        std::fprintf(stderr, "%s: %sthe logs end at t = %.3f s of %.3f s\n", kCmd, tag.c_str(),
                     static_cast<double>(cs.ticks) * s.control_period, s.duration);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %sno summary: %s\n", kCmd, tag.c_str(), e.what());
      merged_all = false;
    }
  }
  if (o.pairs > 1 && !pairs_summary.empty()) {
    // One document for the whole run; each pair-P/ holds the `teleop sim` layout.
    const nlohmann::json top = {
        {"scenario", s.name}, {"duration", s.duration}, {"pairs", pairs_summary}};
    try {
      io::write_json((out / "summary.json").string(), top);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", kCmd, e.what());
      merged_all = false;
    }
  }
  if (merged_all)
    std::printf("wrote %s/summary.json, %s.csv and scenario.json%s\n", out.string().c_str(),
                controller.c_str(), o.pairs > 1 ? " (per pair under pair-<P>/)" : "");
  // Stopped by the user: 130, also when the programs were stopped before they wrote a log
  // (a Ctrl-C within their start-up) and so there are no results.
  if (code == 0 && user_stop) {
    std::fprintf(stderr, "%s: interrupted; %s\n", kCmd,
                 merged_all ? "partial results written" : "no complete results");
    code = kExitInterrupted;
  }
  if (code == 0 && !merged_all) code = 1;
  return code;
}

}  // namespace

void print_run_result(const config::Scenario& scenario, const std::string& controller,
                      const runtime::MergedLogs& m, const nlohmann::json& rt, double wall) {
  const sim::Metrics& x = m.metrics;
  std::printf("%-11s %10s %10s %10s %10s %10s %9s %9s\n", "controller", "rms_track", "rms_dtrack",
              "max|eE|", "final_eE", "rms_eE", "max_Fe", "wall_s");
  std::printf("%-11s %10s %10s %10.6f %10.6f %10.6f %9.4f %9.2f\n", controller.c_str(),
              io::rms_text(x, x.rms_tracking_error).c_str(),
              io::rms_text(x, x.rms_delayed_tracking_error).c_str(), x.max_abs_energy_error,
              x.final_energy_error, x.rms_energy_error, x.max_contact_force, wall);
  auto num = [](const nlohmann::json& j, const char* a, const char* b = nullptr) -> std::string {
    const nlohmann::json* v = &j;
    for (const char* k : {a, b}) {
      if (k == nullptr) break;
      if (!v->is_object() || !v->contains(k)) return "-";
      v = &(*v)[k];
    }
    if (v->is_object() && v->contains("total")) v = &(*v)["total"];
    if (!v->is_number()) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v->get<double>());
    return buf;
  };
  for (const char* side : {"leader", "follower"}) {
    const nlohmann::json& s = rt.value(side, nlohmann::json::object());
    const std::string fault = s.is_object() && s.contains("fault") && s["fault"].is_string()
                                  ? s["fault"].get<std::string>()
                                  : "none";
    std::printf(
        "%-8s jitter p99 %s us, p99.9 %s us, max %s us; overruns %s, rejected %s, lost %s, "
        "safe-holds %s, received %s; modes: %ld engaged, %ld safe-hold ticks%s%s\n",
        side, num(s, "period_jitter_us", "p99").c_str(), num(s, "period_jitter_us", "p999").c_str(),
        num(s, "period_jitter_us", "max").c_str(), num(s, "overruns").c_str(),
        num(s, "rejected").c_str(), num(s, "lost").c_str(), num(s, "safe_hold_entries").c_str(),
        num(s, "samples_received").c_str(),
        side[0] == 'l' ? m.leader_modes[1] : m.follower_modes[1],
        side[0] == 'l' ? m.leader_modes[2] : m.follower_modes[2], fault == "none" ? "" : "; FAULT ",
        fault == "none" ? "" : fault.c_str());
  }
  const nlohmann::json& ch = rt.value("channel", nlohmann::json::object());
  for (const char* d : {"forward", "backward"}) {
    const nlohmann::json& s = ch.value(d, nlohmann::json::object());
    std::printf(
        "channel %-8s %s received, %s forwarded, %s dropped, %s duplicated; release "
        "error p99 %s us, max %s us\n",
        d, num(s, "received").c_str(), num(s, "forwarded").c_str(), num(s, "dropped").c_str(),
        num(s, "duplicated").c_str(), num(s, "release_error_us", "p99").c_str(),
        num(s, "release_error_us", "max").c_str());
  }
  std::printf("units: rad (tracking), J (energies), N (force); wall_s = real run time\n");
  if (m.cut) print_cut_table({{controller, *m.cut}}, scenario);
}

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
