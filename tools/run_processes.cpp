// `teleop run`'s process group (run_processes.hpp).
#include "run_processes.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <thread>

#include "teleop/runtime/program.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::tools {

namespace fs = std::filesystem;
using runtime::realtime_ns;

namespace {

constexpr const char* kCmd = "teleop run";
// How long the programs may take beyond start + duration before they are told to stop
// (the match timeout of the programs is 10 s), and how long after SIGINT before SIGKILL.
constexpr double kOverrunGraceS = 20.0;
constexpr double kKillGraceS = 10.0;

std::atomic<int> g_signals{0};
extern "C" void on_run_signal(int) { g_signals.fetch_add(1); }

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

// The child between fork and exec: only async-signal-safe calls.
[[noreturn]] void exec_child(char* const* argv, int log_fd, int null_fd, pid_t parent) {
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
  execv(argv[0], argv);
  const char msg[] = "teleop run: execv failed\n";
  (void)!write(STDERR_FILENO, msg, sizeof msg - 1);
  _exit(127);
}

// fork + execv with stdout and stderr to the log. Everything the child needs is prepared
// here, before the fork: between fork and exec only async-signal-safe calls.
bool spawn(Child& c) {
  std::vector<std::string> argv_s;
  argv_s.push_back(c.spec.program.string());
  argv_s.insert(argv_s.end(), c.spec.args.begin(), c.spec.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd = ::open(c.spec.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) {
    std::fprintf(stderr, "%s: %s: %s\n", kCmd, c.spec.log.c_str(), std::strerror(errno));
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
  if (pid == 0) exec_child(argv.data(), log_fd, null_fd, parent);
  sigprocmask(SIG_SETMASK, &before, nullptr);
  ::close(log_fd);
  if (null_fd >= 0) ::close(null_fd);
  if (pid < 0) {
    std::fprintf(stderr, "%s: fork: %s\n", kCmd, std::strerror(errno));
    return false;
  }
  c.pid = pid;
  c.running = true;
  return true;
}

}  // namespace

void count_run_signals(bool on) {
  struct sigaction sa {};
  sa.sa_handler = on ? on_run_signal : SIG_DFL;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

int run_signals_seen() { return g_signals.load(); }

std::string Child::label(int pairs) const {
  if (spec.auxiliary) return "teleop " + spec.args.front();  // "teleop record"
  // teleop-device's roles are device-<side>: "teleop-device --role <side>".
  std::string s = spec.role.rfind("device-", 0) == 0 ? "teleop-device --role " + spec.role.substr(7)
                                                     : "teleop-" + spec.role;
  if (spec.role != "channel" && pairs > 1) s += " (pair " + std::to_string(spec.pair) + ")";
  return s;
}

bool Child::failed() const { return !running && !(WIFEXITED(status) && WEXITSTATUS(status) == 0); }

std::string Child::how() const {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  return "ended";
}

bool ProcessGroup::launch(const std::vector<ProcessSpec>& specs) {
  children_.clear();
  children_.reserve(specs.size());
  for (const ProcessSpec& s : specs) children_.push_back(Child{s});
  for (Child& c : children_) {
    if (!spawn(c)) {
      if (c.spec.auxiliary) {
        std::fprintf(stderr, "%s: warning: %s not started: the run goes on without it\n", kCmd,
                     c.label(0).c_str());
        continue;
      }
      launch_failed_ = true;
      stop_all();
      return false;
    }
  }
  return true;
}

void ProcessGroup::forward(int sig, bool auxiliaries) {
  for (Child& c : children_) {
    if (!c.running || (c.spec.auxiliary && !auxiliaries)) continue;
    ::kill(c.pid, sig);
    if (sig == SIGKILL) c.kill_sent = true;
  }
}

void ProcessGroup::stop_all() {
  if (stop_sent_ns_ != 0) return;
  forward(SIGINT, false);
  stop_sent_ns_ = realtime_ns();
}

void ProcessGroup::reap(WaitOutcome& w) {
  for (std::size_t i = 0; i < children_.size(); ++i) {
    Child& c = children_[i];
    if (!c.running) continue;
    int st = 0;
    if (::waitpid(c.pid, &st, WNOHANG) != c.pid) continue;
    c.running = false;
    c.status = st;
    if (c.spec.role != "channel" && !c.spec.auxiliary) w.endpoints_done_ns = realtime_ns();
    // Our SIGINT can arrive before a program has installed its handler: that is our
    // stop, not its failure.
    const bool told = c.spec.auxiliary ? auxiliary_stop_sent_ : stop_sent_ns_ != 0;
    c.stopped_by_us = told && WIFSIGNALED(st) &&
                      (WTERMSIG(st) == SIGINT || (c.kill_sent && WTERMSIG(st) == SIGKILL));
    if (!c.failed() || c.stopped_by_us) continue;
    if (c.spec.auxiliary)
      std::fprintf(stderr, "%s: the recording stopped: %s %s; last lines of %s:\n%s", kCmd,
                   c.label(0).c_str(), c.how().c_str(), c.spec.log.string().c_str(),
                   tail_of(c.spec.log, 5).c_str());
    else if (failure_ < 0)
      failure_ = static_cast<int>(i);
  }
}

bool ProcessGroup::programs_running() const {
  for (const Child& c : children_)
    if (c.running && !c.spec.auxiliary) return true;
  return false;
}

bool ProcessGroup::endpoints_running() const {
  for (const Child& c : children_)
    if (c.running && c.spec.role != "channel" && !c.spec.auxiliary) return true;
  return false;
}

// Ctrl-C once: stop the programs; again (once they were told): kill them.
void ProcessGroup::handle_signals() {
  const int sig = g_signals.load();
  if (sig <= signals_seen_) return;
  signals_seen_ = sig;
  if (stop_sent_ns_ == 0) {
    user_stop_ = true;
    if (!quiet_) std::fprintf(stderr, "%s: stopping the programs (again to kill them)\n", kCmd);
    stop_all();
  } else if (sig >= 2) {
    std::fprintf(stderr, "%s: killing the programs\n", kCmd);
    forward(SIGKILL, true);
  }
}

void ProcessGroup::enforce_deadlines(std::int64_t now, std::int64_t run_end_ns, WaitOutcome& w) {
  if (stop_sent_ns_ == 0 && now > run_end_ns + static_cast<std::int64_t>(kOverrunGraceS * 1e9)) {
    w.timed_out = true;
    std::fprintf(stderr,
                 "%s: the programs still run %.0f s after the end of the run; "
                 "stopping them\n",
                 kCmd, kOverrunGraceS);
    stop_all();
  }
  if (stop_sent_ns_ == 0 || now <= stop_sent_ns_ + static_cast<std::int64_t>(kKillGraceS * 1e9))
    return;
  bool any_unkilled = false;
  for (const Child& c : children_)
    any_unkilled = any_unkilled || (c.running && !c.kill_sent && !c.spec.auxiliary);
  if (any_unkilled) {
    std::fprintf(stderr, "%s: the programs did not stop within %.0f s of SIGINT; killing them\n",
                 kCmd, kKillGraceS);
    forward(SIGKILL, false);
  }
}

WaitOutcome ProcessGroup::wait(std::int64_t run_end_ns, bool quiet,
                               const std::function<void(std::int64_t, bool, bool)>& tick) {
  quiet_ = quiet;
  WaitOutcome w;
  for (;;) {
    reap(w);
    if (!programs_running()) break;
    if (failure_ >= 0) stop_all();
    handle_signals();
    const std::int64_t now = realtime_ns();
    enforce_deadlines(now, run_end_ns, w);
    if (tick) tick(now, stop_sent_ns_ != 0, endpoints_running());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stop_auxiliaries(w);
  w.user_stop = user_stop_;
  return w;
}

// The recorder, once the programs have ended (it has their last samples): SIGINT, which
// makes it write its summary; SIGKILL after kKillGraceS or on another Ctrl-C.
void ProcessGroup::stop_auxiliaries(WaitOutcome& w) {
  bool any = false;
  for (const Child& c : children_) any = any || (c.running && c.spec.auxiliary);
  if (!any) return;
  auxiliary_stop_sent_ = true;
  forward(SIGINT, true);
  const std::int64_t kill_at = realtime_ns() + static_cast<std::int64_t>(kKillGraceS * 1e9);
  bool killed = false;
  for (;;) {
    reap(w);
    any = false;
    for (const Child& c : children_) any = any || c.running;
    if (!any) return;
    const int sig = g_signals.load();
    if (!killed && (realtime_ns() > kill_at || sig > signals_seen_)) {
      signals_seen_ = sig;
      std::fprintf(stderr, "%s: killing teleop record; the recording may lack its summary\n", kCmd);
      forward(SIGKILL, true);
      killed = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

const Child* ProcessGroup::find(const std::string& role) const {
  for (const Child& c : children_)
    if (c.spec.role == role) return &c;
  return nullptr;
}

int ProcessGroup::report(bool not_run, int pairs) const {
  int code = 0;
  if (failure_ >= 0) {
    const Child& f = children_[static_cast<std::size_t>(failure_)];
    std::fprintf(stderr, "%s: %s %s; last lines of %s:\n%s", kCmd, f.label(pairs).c_str(),
                 f.how().c_str(), f.spec.log.string().c_str(), tail_of(f.spec.log, 15).c_str());
    for (const Child& c : children_)
      if (&c != &f && c.failed() && !c.stopped_by_us && !c.spec.auxiliary)
        std::fprintf(stderr, "%s: %s %s too (see %s)\n", kCmd, c.label(pairs).c_str(),
                     c.how().c_str(), c.spec.log.string().c_str());
    const int rc = WIFEXITED(f.status) ? WEXITSTATUS(f.status) : 1;
    code = rc == kExitUsage ? kExitUsage : rc == kExitDds ? kExitDds : 1;
  } else if (not_run) {
    code = 1;
  }
  for (const Child& c : children_)
    if (c.kill_sent)
      std::fprintf(stderr, "%s: %s had to be killed; its log may be incomplete\n", kCmd,
                   c.label(pairs).c_str());
  return code;
}

}  // namespace teleop::tools
