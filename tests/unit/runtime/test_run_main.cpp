// run_main (src/runtime/run_main.hpp): every error class maps to its exit code and to one line
// "<program>: <message>" on stderr (docs/usage.md, "Exit codes"); --help and CLI11's refusals
// keep their codes.
#include <gtest/gtest.h>

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/config/json_reader.hpp"
#include "teleop/io/run_logs.hpp"
#include "teleop/mcap/mcap_writer.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/runtime/run_main.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/transport/dds_error.hpp"
#include "teleop/util/error.hpp"

namespace {

using teleop::runtime::Action;
using teleop::runtime::run_main;

struct Outcome {
  int code;
  std::string err;
  std::string out;
};

// run_main over a fake program whose action (after `teleop-fake [--n N] [sub]`) is `act`.
Outcome run(std::vector<std::string> args, const std::function<int()>& act) {
  args.insert(args.begin(), "teleop-fake");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  testing::internal::CaptureStderr();
  testing::internal::CaptureStdout();
  const int code = run_main("teleop-fake", static_cast<int>(argv.size()), argv.data(),
                            "a fake program", [&](CLI::App& app) -> Action {
                              static int n = 0;
                              app.add_option("--n", n)->check(CLI::Range(0, 9));
                              CLI::App* sub = app.add_subcommand("sub", "a subcommand");
                              sub->add_subcommand("deep", "a nested one");
                              return act;
                            });
  Outcome o{code, "", ""};
  o.out = testing::internal::GetCapturedStdout();
  o.err = testing::internal::GetCapturedStderr();
  return o;
}

template <class E>
std::function<int()> thrower(E e) {
  return [e]() -> int { throw e; };
}

TEST(RunMain, ActionExitCodeIsReturnedAndNothingPrinted) {
  const Outcome o = run({}, [] { return 1; });
  EXPECT_EQ(o.code, 1);
  EXPECT_EQ(o.err, "");
  EXPECT_EQ(run({"--n", "3"}, [] { return 0; }).code, 0);
}

TEST(RunMain, ConfigErrorIsExit2WithOneLine) {
  const Outcome o =
      run({}, thrower(teleop::config::ConfigError("controller.type", "expected one of 'x'")));
  EXPECT_EQ(o.code, 2);
  EXPECT_EQ(o.err, "teleop-fake: controller.type: expected one of 'x'\n");
}

TEST(RunMain, EveryErrorClassMapsToItsCode) {
  struct Case {
    std::function<int()> act;
    int code;
    std::string line;
  };
  const std::vector<Case> cases = {
      {thrower(teleop::InputError("--shard: expected K/N")), 2,
       "teleop-fake: --shard: expected K/N\n"},
      {thrower(teleop::model::UrdfError("link \"a\"", "no inertial")), 2,
       "teleop-fake: link \"a\": no inertial\n"},
      {thrower(teleop::RunError("out/x.csv: cannot open for writing")), 1,
       "teleop-fake: out/x.csv: cannot open for writing\n"},
      {thrower(teleop::mcap::McapError("r.mcap: write failed")), 1,
       "teleop-fake: r.mcap: write failed\n"},
      {thrower(teleop::transport::DdsError("DDS: cannot create participant")), 3,
       "teleop-fake: DDS: cannot create participant\n"},
      {thrower(teleop::security::SecurityError("pki/ca.pem", "expired")), 3,
       "teleop-fake: pki/ca.pem: expired\n"},
      {thrower(teleop::Error(130, "stopped")), 130, "teleop-fake: stopped\n"},
      // Not a teleop::Error: a failure of the run, and still one line.
      {thrower(std::runtime_error("boom")), 1, "teleop-fake: boom\n"},
      {thrower(std::out_of_range("vector")), 1, "teleop-fake: vector\n"},
  };
  for (const Case& c : cases) {
    const Outcome o = run({}, c.act);
    EXPECT_EQ(o.code, c.code) << c.line;
    EXPECT_EQ(o.err, c.line);
  }
}

// The run logs' error is one of the project's: a RunError (exit 1, what teleop merge gives a
// missing or malformed log), not a bare std::runtime_error.
TEST(RunMain, RunLogErrorIsARunError) {
  EXPECT_THROW(throw teleop::io::RunLogError("out/leader.csv: line 3"), teleop::RunError);
  const Outcome o = run({}, thrower(teleop::io::RunLogError("out/leader.csv: line 3")));
  EXPECT_EQ(o.code, 1);
  EXPECT_EQ(o.err, "teleop-fake: out/leader.csv: line 3\n");
}

// A run that failed for several faults (the summaries' RunFaults) names each on a line of its
// own, every line with the program's name.
TEST(RunMain, AnErrorOfSeveralLinesIsOneLineEach) {
  const Outcome o =
      run({}, thrower(teleop::RunError("the plant diverged at t = 1 s\ncannot write out/x.json")));
  EXPECT_EQ(o.code, 1);
  EXPECT_EQ(o.err,
            "teleop-fake: the plant diverged at t = 1 s\nteleop-fake: cannot write out/x.json\n");
}

TEST(RunMain, MessageNamesTheSubcommandsParsed) {
  const auto act = thrower(teleop::InputError("bad"));
  EXPECT_EQ(run({"sub"}, act).err, "teleop-fake sub: bad\n");
  EXPECT_EQ(run({"sub", "deep"}, act).err, "teleop-fake sub deep: bad\n");
}

TEST(RunMain, HelpIsExit0AndRefusedCommandLineExit2) {
  int ran = 0;
  const auto act = [&] { return ++ran; };
  const Outcome help = run({"--help"}, act);
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("Usage"), std::string::npos) << help.out;
  const Outcome range = run({"--n", "12"}, act);
  EXPECT_EQ(range.code, 2);
  EXPECT_NE(range.err.find("--n"), std::string::npos) << range.err;
  EXPECT_EQ(run({"--bogus"}, act).code, 2);
  EXPECT_EQ(ran, 0) << "the action runs only after a command line that parsed";
}

TEST(RunMain, ErrorInSetupIsMappedToo) {
  testing::internal::CaptureStderr();
  char name[] = "teleop-fake";
  char* argv[] = {name};
  const int code = run_main("teleop-fake", 1, argv, "", [](CLI::App&) -> Action {
    throw teleop::config::ConfigError("--plugin", "cannot open x.so");
  });
  EXPECT_EQ(code, 2);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "teleop-fake: --plugin: cannot open x.so\n");
}

}  // namespace
