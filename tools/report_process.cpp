#include "report_process.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>

namespace teleop::tools {

ProcessResult run_process(const std::vector<std::string>& argv, const std::string& cwd) {
  ProcessResult res;
  // Everything the child needs is prepared before fork: after fork only async-signal-safe
  // calls are allowed.
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  // A close-on-exec pipe tells the parent whether exec succeeded: a successful exec closes
  // it with nothing written; a failure writes {step, errno}. This is what lets us tell
  // "gnuplot is not installed" apart from "gnuplot failed".
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    res.error = errno;
    res.failed_step = "pipe";
    return res;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    res.error = errno;
    res.failed_step = "fork";
    close(fds[0]);
    close(fds[1]);
    return res;
  }
  if (pid == 0) {
    close(fds[0]);
    int report[2] = {0, 0};
    if (chdir(cwd.c_str()) != 0) {
      report[0] = 1;
    } else {
      execvp(args[0], args.data());
      report[0] = 2;
    }
    report[1] = errno;
    ssize_t unused = write(fds[1], report, sizeof report);
    (void)unused;
    _exit(127);
  }
  close(fds[1]);
  int report[2] = {0, 0};
  ssize_t n;
  do {
    n = read(fds[0], report, sizeof report);
  } while (n < 0 && errno == EINTR);
  close(fds[0]);

  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (n == static_cast<ssize_t>(sizeof report)) {
    res.failed_step = report[0] == 1 ? "chdir" : "exec";
    res.error = report[1];
    return res;
  }
  res.started = true;
  if (WIFEXITED(status)) res.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) res.signal = WTERMSIG(status);
  return res;
}

}  // namespace teleop::tools
