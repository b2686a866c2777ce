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

#include "teleop/transport/transport_factory.hpp"

namespace teleop::runtime {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int) { g_stop.store(true); }

std::int64_t clock_ns(clockid_t c) noexcept {
  timespec ts{};
  clock_gettime(c, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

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

bool load_program_plugins(const char* program, const ProgramOptions& o) {
  try {
    config::load_plugins(o.plugins);
  } catch (const std::runtime_error& e) {
    std::cerr << program << ": --plugin: " << e.what() << "\n";
    return false;
  }
  return true;
}

bool load_program_scenario(const char* program, ProgramOptions& o, config::Scenario& s) {
  if (!o.cpus.empty()) {
    // First, while this is the only thread: the threads started later (Cyclone's, the log
    // writer) inherit the mask.
    try {
      set_cpu_affinity(parse_cpu_list(o.cpus));
    } catch (const std::exception& e) {
      std::cerr << program << ": --cpus " << o.cpus << ": " << e.what() << "\n";
      return false;
    }
  }
  // --duration is the scenario's duration, checked against its range like any other.
  if (o.duration > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "duration=%.17g", o.duration);
    o.overrides.emplace_back(buf);
  }
  if (!load_program_plugins(program, o)) return false;
  try {
    s = config::load_scenario(o.config, o.overrides);
  } catch (const config::ConfigError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return false;
  }
  o.duration = s.duration;
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) {
    std::cerr << program << ": --out " << o.out << ": " << ec.message() << "\n";
    return false;
  }
  return true;
}

bool load_pair_scenarios(const char* program, const ProgramOptions& o,
                         std::vector<config::Scenario>& out) {
  if (!load_program_plugins(program, o)) return false;
  std::vector<std::vector<std::string>> per(o.pairs.size(), o.overrides);
  for (const std::string& e : o.pair_sets) {
    const size_t colon = e.find(':');
    std::uint32_t id = 0;
    bool ok = colon != std::string::npos && colon > 0;
    if (ok) {
      try {
        size_t used = 0;
        const unsigned long v = std::stoul(e.substr(0, colon), &used);
        ok = used == colon && v <= 1'000'000ul;
        id = static_cast<std::uint32_t>(v);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok) {
      std::cerr << program << ": --pair-set " << e
                << ": expected ID:K=V, e.g. 1:delay.forward.value=0.05\n";
      return false;
    }
    size_t idx = o.pairs.size();
    for (size_t i = 0; i < o.pairs.size(); ++i)
      if (o.pairs[i] == id) idx = i;
    if (idx == o.pairs.size()) {
      std::cerr << program << ": --pair-set " << e << ": pair " << id
                << " is not relayed (add --pair " << id << ")\n";
      return false;
    }
    per[idx].push_back(e.substr(colon + 1));
  }
  out.clear();
  for (size_t i = 0; i < o.pairs.size(); ++i) {
    try {
      out.push_back(config::load_scenario(o.config, per[i]));
    } catch (const config::ConfigError& err) {
      std::cerr << program << ": pair " << o.pairs[i] << ": " << err.what() << "\n";
      return false;
    }
  }
  return true;
}

std::vector<int> parse_cpu_list(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("expected a CPU list such as 0, 0-1 or 0,2-3 (" + why + ")");
  };
  if (text.empty()) throw bad("empty");
  constexpr int kMaxCpu = CPU_SETSIZE - 1;
  const auto number = [&](const std::string& t) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos)
      throw bad("'" + t + "' is not a CPU number");
    if (t.size() > 5 || std::stoi(t) > kMaxCpu)
      throw bad("CPU " + t + " is beyond " + std::to_string(kMaxCpu));
    return std::stoi(t);
  };
  std::vector<bool> in(static_cast<std::size_t>(kMaxCpu) + 1, false);
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    const std::size_t dash = item.find('-');
    const int lo = number(item.substr(0, dash));
    const int hi = dash == std::string::npos ? lo : number(item.substr(dash + 1));
    if (hi < lo) throw bad("range " + item + " runs backwards");
    for (int c = lo; c <= hi; ++c) in[static_cast<std::size_t>(c)] = true;
    pos = comma + 1;
  }
  std::vector<int> cpus;
  for (int c = 0; c <= kMaxCpu; ++c)
    if (in[static_cast<std::size_t>(c)]) cpus.push_back(c);
  return cpus;
}

void set_cpu_affinity(const std::vector<int>& cpus) {
  cpu_set_t set;
  CPU_ZERO(&set);
  for (const int c : cpus)
    if (c >= 0 && c < CPU_SETSIZE) CPU_SET(c, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    const int err = errno;
    throw std::system_error(
        err, std::generic_category(),
        err == EINVAL ? "none of these CPUs is online here" : "sched_setaffinity");
  }
}

namespace {
// Touches the next kPrefaultStack bytes of this thread's stack, so that the real-time
// loop's deeper calls do not take a first-touch page fault (locked by MCL_ONFAULT from
// then on). noinline: the array must live in a frame of its own below the caller's.
constexpr std::size_t kPrefaultStack = 256 * 1024;
__attribute__((noinline)) void prefault_stack() {
  unsigned char stack[kPrefaultStack];
  for (std::size_t i = 0; i < kPrefaultStack; i += 4096) stack[i] = 0;
  asm volatile("" : : "r"(stack) : "memory");  // the stores must happen
}
}  // namespace

RealtimeStatus enter_realtime(const char* program, int priority, bool quiet) {
  (void)prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  RealtimeStatus st;
  st.requested_priority = priority;
  if (priority <= 0) {
    st.sched_fifo_error = st.memory_lock_error = "not requested (--rt-priority 0)";
    return st;
  }
  rlimit lim{};
  if (getrlimit(RLIMIT_MEMLOCK, &lim) == 0)
    st.memlock_limit_bytes =
        lim.rlim_cur == RLIM_INFINITY ? -1 : static_cast<std::int64_t>(lim.rlim_cur);
  // MCL_ONFAULT: lock pages as they are touched instead of populating every mapping. With
  // plain MCL_CURRENT | MCL_FUTURE each thread's whole 8 MiB stack and every heap arena
  // were faulted in and locked (~100 MB per endpoint). What the loop uses was touched
  // during set-up; its stack is pre-faulted below. Kernels before 4.4 lack the flag.
  int flags = MCL_CURRENT | MCL_FUTURE;
#ifdef MCL_ONFAULT
  flags |= MCL_ONFAULT;
#endif
  if (mlockall(flags) == 0 || mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    st.memory_locked = true;
  } else {
    const int err = errno;
    st.memory_lock_error = std::string("mlockall: ") + std::strerror(err);
    if (err == ENOMEM || err == EPERM)
      st.memory_lock_error +=
          " (RLIMIT_MEMLOCK " +
          (st.memlock_limit_bytes < 0 ? std::string("unlimited")
                                      : std::to_string(st.memlock_limit_bytes) + " B") +
          "; needs CAP_IPC_LOCK or a larger ulimit -l)";
    if (!quiet)
      std::cerr << program << ": warning: running without locked memory: "
                << st.memory_lock_error << " (page faults may delay the loop)\n";
  }
  prefault_stack();
  sched_param sp{};
  sp.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
    st.sched_fifo = true;
  } else {
    st.sched_fifo_error = std::string("sched_setscheduler: ") + std::strerror(errno);
    std::cerr << program << ": warning: SCHED_FIFO " << priority << ": " << std::strerror(errno)
              << "; running with normal scheduling (expect more period jitter)\n";
  }
  return st;
}

nlohmann::json realtime_json(const RealtimeStatus& s) {
  auto or_null = [](const std::string& e) {
    return e.empty() ? nlohmann::json(nullptr) : nlohmann::json(e);
  };
  return {{"requested_priority", s.requested_priority},
          {"sched_fifo", s.sched_fifo},
          {"sched_fifo_error", or_null(s.sched_fifo_error)},
          {"memory_locked", s.memory_locked},
          {"memory_lock_error", or_null(s.memory_lock_error)},
          {"memlock_limit_bytes", s.memlock_limit_bytes < 0 ? nlohmann::json(nullptr)
                                                            : nlohmann::json(s.memlock_limit_bytes)},
          {"receive_threads_promoted", s.receive_threads_promoted}};
}

int promote_threads(const char* program, std::initializer_list<const char*> names, int priority,
                    bool quiet) {
  if (priority <= 0) return 0;
  namespace fs = std::filesystem;
  int promoted = 0;
  bool warned = false;
  std::error_code ec;
  for (const fs::directory_entry& task : fs::directory_iterator("/proc/self/task", ec)) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    if (!std::getline(comm, name)) continue;
    bool wanted = false;
    for (const char* n : names) wanted = wanted || name == n;
    if (!wanted) continue;
    const pid_t tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
    sched_param sp{};
    sp.sched_priority = priority;
    if (sched_setscheduler(tid, SCHED_FIFO, &sp) == 0) {
      ++promoted;
    } else if (!warned && !quiet) {
      warned = true;
      std::cerr << program << ": warning: SCHED_FIFO " << priority << " for thread " << name << ": "
                << std::strerror(errno) << "\n";
    }
  }
  return promoted;
}

int promote_dds_receive_threads(const char* program, int priority, bool quiet) {
  return promote_threads(program, {"recv", "recvUC", "recvMC"}, priority, quiet);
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

std::int64_t monotonic_ns() noexcept { return clock_ns(CLOCK_MONOTONIC); }
std::int64_t realtime_ns() noexcept { return clock_ns(CLOCK_REALTIME); }

void sleep_until_monotonic(std::int64_t t_ns, const std::atomic<bool>* stop) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (stop && stop->load(std::memory_order_relaxed)) return;
  }
}

std::int64_t monotonic_from_realtime(std::int64_t realtime_ns_value) noexcept {
  // Read the two clocks back to back, taking the pair with the smallest gap between two
  // monotonic reads around the realtime read: the offset is good to well below 1 µs.
  std::int64_t best_gap = INT64_MAX, offset = 0;
  for (int i = 0; i < 5; ++i) {
    const std::int64_t m0 = monotonic_ns();
    const std::int64_t r = realtime_ns();
    const std::int64_t m1 = monotonic_ns();
    if (m1 - m0 < best_gap) {
      best_gap = m1 - m0;
      offset = r - (m0 + (m1 - m0) / 2);
    }
  }
  return realtime_ns_value - offset;
}

bool check_dds_environment(const char* program) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (uri == nullptr || *uri == '\0') {
    std::cerr << program
              << ": CYCLONEDDS_URI is not set; refusing to run on Cyclone DDS's default "
                 "configuration (it uses the machine's external interface). Set it, e.g. "
                 "export CYCLONEDDS_URI=file://$PWD/config/dds/loopback.xml (one machine) or "
                 "a copy of config/dds/lan.xml (separate machines)\n";
    return false;
  }
  return true;
}

bool check_transport(const char* program, const std::string& transport) {
  if (!transport::transport_built(transport)) {
    std::cerr << program << ": --transport " << transport
              << ": not in this build (configure with -DTELEOP_WITH_FASTDDS=ON)\n";
    return false;
  }
  const std::string problem = transport::transport_environment_problem(transport);
  if (!problem.empty()) {
    std::cerr << program << ": --transport " << transport << ": " << problem << "\n";
    return false;
  }
  // Always, --quiet or not: the logs of a run say which vendor and which file each program used.
  std::cerr << program << ": transport " << transport << ", configuration "
            << transport::transport_config(transport) << "\n";
  return true;
}

std::uint64_t new_session_id() {
  std::uint64_t id = 0;
  while (id == 0) {
    const ssize_t n = getrandom(&id, sizeof id, 0);
    if (n != static_cast<ssize_t>(sizeof id)) {
      if (n < 0 && errno == EINTR) continue;
      throw std::system_error(errno, std::generic_category(), "getrandom");
    }
  }
  return id;
}

}  // namespace teleop::runtime
