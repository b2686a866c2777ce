#pragma once

#include <string>
#include <vector>

namespace teleop::tools {

/// How a child process ended.
struct ProcessResult {
  bool started = false;     // false: it never ran, see failed_step and error
  std::string failed_step;  // "pipe", "fork", "chdir" or "exec" when !started
  int error = 0;            // errno of the failed step
  int exit_code = -1;       // exit status when it exited normally
  int signal = 0;           // the signal that killed it, else 0
  bool ok() const { return started && signal == 0 && exit_code == 0; }
};

/// Runs argv[0] (looked up on PATH) with working directory cwd, inheriting stdio, and
/// waits for it. No shell is involved, so arguments need no quoting.
ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd);

}  // namespace teleop::tools
