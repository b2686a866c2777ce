// The three programs' loaders (runtime/program.hpp, runtime/program_bus.hpp) throw a
// teleop::Error with the exit code of docs/usage.md, "Exit codes", and print nothing: the
// programs' run_main prints the one line (docs/architecture.md, "Errors").
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "teleop/config/json_reader.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/util/error.hpp"
#include "test_support.hpp"

namespace {

using teleop::runtime::ProgramOptions;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

struct Thrown {
  int code = -1;        // exit_code(), -1: not a teleop::Error
  std::string what;     // "" if nothing was thrown
  std::string printed;  // stderr while it ran
};

// Runs f, capturing stderr and what it throws.
Thrown thrown_by(const std::function<void()>& f) {
  Thrown t;
  testing::internal::CaptureStderr();
  try {
    f();
  } catch (const teleop::Error& e) {
    t.code = e.exit_code();
    t.what = e.what();
  } catch (const std::exception& e) {
    t.what = e.what();
  }
  t.printed = testing::internal::GetCapturedStderr();
  return t;
}

ProgramOptions paper_options(const std::string& out) {
  ProgramOptions o;
  o.config = kPaper;
  o.domain = 0;
  o.out = out;
  return o;
}

// Restores an environment variable at the end of a scope.
class EnvGuard {
 public:
  explicit EnvGuard(const char* name) : name_(name) {
    if (const char* v = std::getenv(name)) old_ = v;
  }
  ~EnvGuard() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(ProgramConfig, SetUpThrowsTheOptionsErrorAndPrintsNothing) {
  teleop::testing::TempDir tmp;
  const std::string file = (tmp.path() / "file").string();
  std::ofstream(file) << "x";
  const struct {
    std::function<void(ProgramOptions&)> spoil;
    std::string what;  // the start of what()
  } cases[] = {
      {[](ProgramOptions& o) { o.cpus = "x"; },
       "--cpus x: expected a CPU list such as 0, 0-1 or 0,2-3"},
      {[&](ProgramOptions& o) { o.out = file + "/sub"; }, "--out " + file + "/sub: "},
      {[](ProgramOptions& o) { o.plugins = {"/nonexistent.so"}; },
       "--plugin: plugin /nonexistent.so: "},
      {[](ProgramOptions& o) { o.overrides = {"controller.kd=-1"}; },
       kPaper + ": controller.kd: expected"},
      {[](ProgramOptions& o) { o.duration = 1e300; }, kPaper + ": duration: expected"},
  };
  for (const auto& c : cases) {
    ProgramOptions o = paper_options((tmp.path() / "out").string());
    c.spoil(o);
    teleop::config::Scenario s;
    const Thrown t = thrown_by([&] { teleop::runtime::set_up_program(o, s); });
    SCOPED_TRACE(c.what);
    EXPECT_EQ(t.code, teleop::kExitUsage) << t.what;
    EXPECT_EQ(t.what.rfind(c.what, 0), 0u) << t.what;
    EXPECT_EQ(t.printed, "");
  }
  // The control: the same options unspoiled set up, read the duration and create --out.
  ProgramOptions o = paper_options((tmp.path() / "out").string());
  teleop::config::Scenario s;
  ASSERT_EQ(thrown_by([&] { teleop::runtime::set_up_program(o, s); }).what, "");
  EXPECT_EQ(o.duration, s.duration);
  EXPECT_TRUE(std::filesystem::is_directory(tmp.path() / "out"));
}

TEST(ProgramConfig, PairSetsThrowNamingTheEntryOrThePair) {
  ProgramOptions o = paper_options("unused");
  o.pairs = {1, 2};
  const struct {
    std::string entry, what;
  } cases[] = {
      {"delay.forward.mean=0.5", "--pair-set delay.forward.mean=0.5: expected ID:K=V"},
      {"x:delay.forward.mean=0.5", "--pair-set x:delay.forward.mean=0.5: expected ID:K=V"},
      {"3:delay.forward.mean=0.5", "--pair-set 3:delay.forward.mean=0.5: pair 3 is not relayed"},
      {"2:delay.nonsense=1", "pair 2: " + kPaper + ": delay.nonsense: unknown key"},
  };
  for (const auto& c : cases) {
    o.pair_sets = {c.entry};
    const Thrown t = thrown_by([&] { (void)teleop::runtime::load_pair_scenarios(o); });
    SCOPED_TRACE(c.entry);
    EXPECT_EQ(t.code, teleop::kExitUsage) << t.what;
    EXPECT_EQ(t.what.rfind(c.what, 0), 0u) << t.what;
    EXPECT_EQ(t.printed, "");
  }
  o.pair_sets = {"2:controller.kd=3"};
  std::vector<teleop::config::Scenario> per;
  ASSERT_EQ(thrown_by([&] { per = teleop::runtime::load_pair_scenarios(o); }).what, "");
  ASSERT_EQ(per.size(), 2u);
  EXPECT_NE(per[0].json.dump(), per[1].json.dump()) << "pair 2 has its own override";
}

TEST(ProgramConfig, TransportChecksThrowNamingTheVariable) {
  EnvGuard guard("CYCLONEDDS_URI");
  ::unsetenv("CYCLONEDDS_URI");
  Thrown t = thrown_by([] { teleop::runtime::check_transport("teleop-x", "cyclonedds"); });
  EXPECT_EQ(t.code, teleop::kExitUsage);
  EXPECT_EQ(t.what.rfind("--transport cyclonedds: ", 0), 0u) << t.what;
  EXPECT_NE(t.what.find("CYCLONEDDS_URI"), std::string::npos) << t.what;
  EXPECT_EQ(t.printed, "");
  t = thrown_by([] { teleop::runtime::check_dds_environment(); });
  EXPECT_EQ(t.code, teleop::kExitUsage);
  EXPECT_EQ(t.what.rfind("CYCLONEDDS_URI is not set", 0), 0u) << t.what;
  EXPECT_EQ(t.printed, "");
  // Set, the check passes and says which file the program uses: a progress line, not an error.
  ::setenv("CYCLONEDDS_URI", "file:///dev/null", 1);
  t = thrown_by([] { teleop::runtime::check_transport("teleop-x", "cyclonedds"); });
  EXPECT_EQ(t.what, "");
  EXPECT_EQ(t.printed, "teleop-x: transport cyclonedds, configuration file:///dev/null\n");
}

TEST(ProgramConfig, BadCredentialsThrowBeforeAnyParticipantWithExitThree) {
  teleop::testing::TempDir tmp;
  const std::string pki = (tmp.path() / "no-pki").string();
  const Thrown t = thrown_by([&] {
    (void)teleop::runtime::make_program_bus("teleop-x", "cyclonedds", pki, 0, 8, "leader-0",
                                            teleop::security::leader_access(0));
  });
  EXPECT_EQ(t.code, teleop::kExitDds) << t.what;
  EXPECT_EQ(t.what.rfind("DDS Security: " + pki + "/identity_ca.pem: missing", 0), 0u) << t.what;
  EXPECT_EQ(t.printed, "");
}

}  // namespace
