#include "teleop/runtime/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <system_error>

#include "teleop/util/error.hpp"

namespace teleop::runtime {

std::vector<int> parse_cpu_list(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return InputError("expected a CPU list such as 0, 0-1 or 0,2-3 (" + why + ")");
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
      std::cerr << program << ": warning: running without locked memory: " << st.memory_lock_error
                << " (page faults may delay the loop)\n";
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
  return {
      {"requested_priority", s.requested_priority},
      {"sched_fifo", s.sched_fifo},
      {"sched_fifo_error", or_null(s.sched_fifo_error)},
      {"memory_locked", s.memory_locked},
      {"memory_lock_error", or_null(s.memory_lock_error)},
      {"memlock_limit_bytes",
       s.memlock_limit_bytes < 0 ? nlohmann::json(nullptr) : nlohmann::json(s.memlock_limit_bytes)},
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

}  // namespace teleop::runtime
