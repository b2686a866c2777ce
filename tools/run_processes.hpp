#pragma once
// `teleop run`'s process group: the programs of a plan started with fork/exec, watched with
// waitpid, stopped with SIGINT (Ctrl-C, a failure, an overrun) and SIGKILL when they do not
// stop, and what became of them as the run's exit code.
#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "run_plan.hpp"

namespace teleop::tools {

/// SIGINT and SIGTERM counted (on), or their default action again (off). From `on` until
/// `off` a Ctrl-C does not end teleop run: ProcessGroup::wait forwards it.
void count_run_signals(bool on);
/// How many SIGINT/SIGTERM arrived since count_run_signals(true).
int run_signals_seen();

struct Child {
  ProcessSpec spec;
  pid_t pid = -1;
  bool running = false;
  int status = 0;              // waitpid status once exited
  bool kill_sent = false;      // we sent SIGKILL
  bool stopped_by_us = false;  // ended by our SIGINT/SIGKILL before handling it

  /// "teleop-leader", with " (pair P)" for an endpoint when there are several pairs.
  std::string label(int pairs) const;
  bool failed() const;
  /// "exited with code N", "was killed by signal N (name)".
  std::string how() const;
};

/// How the wait ended.
struct WaitOutcome {
  bool user_stop = false;  // SIGINT/SIGTERM to teleop run
  bool timed_out = false;  // still running 20 s after the end of the run
  /// When the last leader/follower exited (CLOCK_REALTIME ns): the channel then still
  /// releases what it holds, up to the largest delay.
  std::int64_t endpoints_done_ns = 0;
};

class ProcessGroup {
 public:
  /// Starts the processes in order, each with its own process group and its output to its
  /// log; false (and the ones started are told to stop) when one cannot be started.
  bool launch(const std::vector<ProcessSpec>& specs);
  /// Until every program has exited: reaps them, stops all on the first failure, on
  /// Ctrl-C (again: SIGKILL), or 20 s after `run_end_ns` (t = 0 + duration; the programs'
  /// match timeout is 10 s); SIGKILL 10 s after a SIGINT that was not obeyed. `tick(now_ns,
  /// stopping, endpoints_running)` is called every 20 ms for the status lines. Then the
  /// auxiliary processes (the recorder) get SIGINT, and SIGKILL 10 s later or on another
  /// Ctrl-C.
  WaitOutcome wait(std::int64_t run_end_ns, bool quiet,
                   const std::function<void(std::int64_t, bool, bool)>& tick);
  /// What went wrong on stderr and the exit code it makes (0 if nothing): the first
  /// failure's own code where it is a usage or DDS error, else 1; 1 also when `not_run`
  /// (a launch failure, an overrun) without a failing program.
  int report(bool not_run, int pairs) const;
  bool launch_failed() const { return launch_failed_; }
  const std::vector<Child>& children() const { return children_; }
  /// The process of `role` (e.g. "recorder"), or nullptr.
  const Child* find(const std::string& role) const;

 private:
  void reap(WaitOutcome& w);
  /// `sig` to the running programs, and to the recorder too if `auxiliaries`.
  void forward(int sig, bool auxiliaries);
  void stop_auxiliaries(WaitOutcome& w);
  void stop_all();
  void handle_signals();
  void enforce_deadlines(std::int64_t now, std::int64_t run_end_ns, WaitOutcome& w);
  bool programs_running() const;
  bool endpoints_running() const;

  std::vector<Child> children_;
  int failure_ = -1;  // index of the first failure in children_
  bool launch_failed_ = false;
  int signals_seen_ = 0;
  std::int64_t stop_sent_ns_ = 0;  // when SIGINT was forwarded, 0 = not yet
  bool quiet_ = false;
  bool user_stop_ = false;
  bool auxiliary_stop_sent_ = false;
};

}  // namespace teleop::tools
