// `teleop run` stopped from outside (issue 22 item 8; docs/system.md, "Exit codes";
// docs/security.md, "How the programs use it"):
//  - SIGINT at any moment of its start, from before the programs are launched to after
//    they run: exit code 130 (not 1 because the programs were stopped before they wrote a
//    log), with no program of the run left;
//  - --secure's throw-away PKI: the CA keys are gone as soon as the run's credentials are
//    issued, and a run killed by SIGKILL (which can remove nothing) leaves a directory that
//    the next --secure run removes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "runtime_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::kBin;
using teleop::testing::kPaper;
using teleop::testing::Process;
using teleop::testing::read_file;
using teleop::testing::TempDir;

// The serial program tests' domains, 20..99 (tests/support/runtime_test_support.hpp, RuntimeTest).
int own_domain(int k = 0) { return 20 + static_cast<int>((getpid() + k) % 80); }

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

/// The processes whose command line contains `text` (the run's --out folder, which each of
/// its programs is given).
std::vector<pid_t> processes_with(const std::string& text) {
  std::vector<pid_t> found;
  for (const fs::directory_entry& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = read_file(e.path().string() + "/cmdline");
    for (char& c : cmdline) c = c == '\0' ? ' ' : c;
    if (cmdline.find(text) != std::string::npos && std::stoi(name) != getpid())
      found.push_back(std::stoi(name));
  }
  return found;
}

std::vector<std::string> run_argv(const std::string& out, int domain, double duration,
                                  std::vector<std::string> extra = {}) {
  std::vector<std::string> a{
      kBin + "/teleop",       "run",   kPaper, "--duration", std::to_string(duration), "--domain",
      std::to_string(domain), "--out", out};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// The issue: a SIGINT while the programs started stopped them before they wrote a log, and
// `teleop run` then exited 1 ("no summary"); one that reached a program between its fork and
// its exec was lost, and that program ran on until killed 10 s later. Now: 130 at any moment.
// Before `teleop run` reaches its handler (the dynamic loader's time, up to ~0.1 s on a
// loaded machine) SIGINT's default action ends it, which a shell reports as 130 as well and
// leaves nothing started; from 0.8 s on it must be its own exit.
TEST(RunSignals, SigintDuringStartExits130WithNothingLeftRunning) {
  TempDir tmp;
  for (const double after_s : {0.05, 0.1, 0.15, 0.25, 0.35, 0.5, 0.8, 1.2, 3.0}) {
    SCOPED_TRACE("SIGINT after " + std::to_string(after_s) + " s");
    const std::string out = (tmp.path() / ("sigint-" + std::to_string(after_s))).string();
    fs::create_directories(out);
    Process run(run_argv(out, own_domain(), 5.0, {"--quiet"}), out + "/run.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(long(after_s * 1000)));
    run.signal(SIGINT);
    const int code = run.wait(30.0);  // 128 + N if killed by signal N, as a shell says
    ASSERT_NE(code, -1) << "still running 30 s after SIGINT\n" << run.log();
    EXPECT_EQ(code, 130) << describe(run.raw_status()) << "\n" << run.log();
    if (after_s >= 0.8) {
      EXPECT_TRUE(WIFEXITED(run.raw_status())) << describe(run.raw_status());
    }
    EXPECT_EQ(processes_with(out).size(), 0u) << "programs of the run still running";
  }
}

/// The throw-away PKI directory `teleop run --secure` names on its first line.
std::string pki_dir_of(const std::string& log, Process& run) {
  const std::string tag = "throw-away PKI in ";
  for (int i = 0; i < 600; ++i) {
    const std::string text = read_file(log);
    const size_t at = text.find(tag);
    if (at != std::string::npos && text.find(')', at) != std::string::npos)
      return text.substr(at + tag.size(), text.find(')', at) - at - tag.size());
    if (run.wait(0.0) != -1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return "";
}

std::vector<std::string> pki_dirs_in(const fs::path& tmp) {
  std::vector<std::string> dirs;
  for (const fs::directory_entry& e : fs::directory_iterator(tmp))
    if (e.path().filename().string().rfind("teleop-pki-", 0) == 0) dirs.push_back(e.path());
  return dirs;
}

TEST(RunSecure, ThrowAwayPkiWithoutCaKeysAndRemovedAfterSigkill) {
  TempDir tmp;  // TMPDIR of both runs: their PKIs are made here, away from other runs'
  const fs::path pki_tmp = tmp.path() / "tmp";
  fs::create_directories(pki_tmp);
  ASSERT_EQ(setenv("TMPDIR", pki_tmp.c_str(), 1), 0);
  const std::string out1 = (tmp.path() / "killed").string(), out2 = (tmp.path() / "next").string();
  fs::create_directories(out1);
  fs::create_directories(out2);

  Process killed(run_argv(out1, own_domain(), 30.0, {"--secure"}), out1 + "/run.log");
  const std::string dir = pki_dir_of(out1 + "/run.log", killed);
  ASSERT_FALSE(dir.empty()) << read_file(out1 + "/run.log");
  ASSERT_TRUE(fs::is_directory(dir));
  EXPECT_TRUE(fs::exists(fs::path(dir) / "leader-0.key.pem"));  // the run's own credentials
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find("ca.key"), std::string::npos)
        << "a CA private key during the run: " << e.path();
  EXPECT_FALSE(fs::exists(fs::path(dir) / "ca"));

  killed.signal(SIGKILL);
  ASSERT_EQ(killed.wait(10.0), 128 + SIGKILL);
  // Its programs stop on their own (parent-death signal); the directory stays behind.
  for (int i = 0; i < 300 && !processes_with(out1).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(processes_with(out1).size(), 0u);
  EXPECT_TRUE(fs::is_directory(dir));

  Process next(run_argv(out2, own_domain(1), 0.5, {"--secure", "--quiet"}), out2 + "/run.log");
  EXPECT_EQ(next.wait(120.0), 0) << next.log();
  EXPECT_FALSE(fs::exists(dir)) << "the killed run's PKI is still there";
  EXPECT_EQ(pki_dirs_in(pki_tmp).size(), 0u);
  unsetenv("TMPDIR");
}

}  // namespace
