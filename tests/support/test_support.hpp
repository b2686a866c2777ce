#pragma once
// Helpers shared by the tests that run the programs: quoting, running a command with its
// output and exit code, and a temporary folder removed at the end of the test.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace teleop::testing {

/// For /bin/sh: build and source directories may contain spaces or quotes.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct CommandResult {
  int code = -1;       // exit status; -1 if the command did not exit normally
  std::string output;  // stdout and stderr
};

/// Runs `command 2>&1` through /bin/sh.
inline CommandResult run_command(const std::string& command) {
  CommandResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  if (status != -1 && WIFEXITED(status)) r.code = WEXITSTATUS(status);
  return r;
}

/// Runs `build/bin/teleop ARGS`.
inline CommandResult run_teleop(const std::string& args) {
  return run_command(shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " " + args);
}

/// A fresh folder under the system's temp directory, removed with its contents.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "teleop_test_XXXXXX").string();
    if (mkdtemp(tmpl.data())) path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace teleop::testing
