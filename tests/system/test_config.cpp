// Configuration errors (docs/config.md, "Validation and errors"; json_reader.hpp): every class of
// mistake in a scenario file or on the command line makes `teleop sim` exit with 2 and
// name the JSON path of the field, and config::load_scenario throws config::ConfigError
// whose path() is that field. Each case edits a copy of config/paper.json (nlohmann::json)
// in a temporary folder that is removed afterwards.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using teleop::config::ConfigError;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";
const std::string kTeleop = std::string(TELEOP_BIN_DIR) + "/teleop";

json paper() {
  std::ifstream in(kPaper);
  return json::parse(in);
}

using teleop::testing::CommandResult;
using teleop::testing::run_teleop;
using teleop::testing::shell_quote;

/// A fresh temporary folder per test, removed in TearDown.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    dir_ = fs::temp_directory_path() /
           ("teleop_test_config_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const json& j, const std::string& name = "scenario.json") const {
    return write_text(j.dump(2), name);
  }
  std::string write_text(const std::string& text, const std::string& name) const {
    const fs::path p = dir_ / name;
    std::ofstream out(p);
    out << text;
    return p.string();
  }
  std::string out_dir() const { return (dir_ / "out").string(); }
  /// `teleop sim CONFIG [--duration 0.01] --out DIR/out --quiet EXTRA`
  CommandResult sim(const std::string& config, const std::string& extra = "",
                    bool short_run = true) const {
    return run_teleop("sim " + shell_quote(config) + (short_run ? " --duration 0.01" : "") +
                      " --out " + shell_quote(out_dir()) + " --quiet " + extra);
  }
  fs::path dir_;
};

/// Expects load_scenario to throw a ConfigError whose path() is `path`.
void expect_config_error(const std::string& file, const std::vector<std::string>& sets,
                         const std::string& path) {
  try {
    teleop::config::load_scenario(file, sets);
    ADD_FAILURE() << "load_scenario accepted " << file << " (expected an error at " << path << ")";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
    EXPECT_NE(std::string(e.what()).find(path + ": "), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------
// The unmodified scenario is accepted: the error cases below fail for their edit alone.

class SimCli : public TempDirTest {};

TEST_F(SimCli, PaperScenarioRuns) {
  const CommandResult r = sim(kPaper);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(fs::path(out_dir()) / "summary.json"));
  EXPECT_TRUE(fs::exists(fs::path(out_dir()) / "afpd_d.csv"));
  const std::string copy = write(paper());
  EXPECT_EQ(sim(copy).code, 0);
  EXPECT_NO_THROW(teleop::config::load_scenario(copy));
}

// ---------------------------------------------------------------------------------------
// One edit of config/paper.json per case.

struct ErrorCase {
  const char* name;
  std::function<void(json&)> edit;
  const char* path;  // the field the error must name
  bool short_run;    // false: no --duration (it would override the edited duration)
};

void PrintTo(const ErrorCase& c, std::ostream* os) { *os << c.name << " (" << c.path << ")"; }

std::vector<ErrorCase> error_cases() {
  return {
      {"UnknownTopLevelKey", [](json& j) { j["foo"] = 1; }, "foo", true},
      {"UnknownNestedKey", [](json& j) { j["controller"]["fls"]["foo"] = 1; }, "controller.fls.foo",
       true},
      {"UnknownKeyInArrayElement", [](json& j) { j["delay"]["forward"]["terms"][1]["bar"] = 0; },
       "delay.forward.terms[1].bar", true},
      {"MissingDuration", [](json& j) { j.erase("duration"); }, "duration", false},
      {"MissingControllerKb", [](json& j) { j["controller"].erase("kb"); }, "controller.kb", true},
      {"DurationAsString", [](json& j) { j["duration"] = "30"; }, "duration", false},
      {"KdAsString", [](json& j) { j["controller"]["kd"] = "5"; }, "controller.kd", true},
      {"LeaderQ0ThreeNumbers",
       [](json& j) {
         j["leader"]["q0"] = {0.4, 1.2, 0.1};
       },
       "leader.q0", true},
      {"FollowerMassOneNumber", [](json& j) { j["follower"]["robot"]["m"] = {0.23}; },
       "follower.robot.m", true},
      {"LeaderMassZero", [](json& j) { j["leader"]["robot"]["m"][0] = 0.0; }, "leader.robot.m[0]",
       true},
      {"LeaderMassNegative", [](json& j) { j["leader"]["robot"]["m"][0] = -0.12; },
       "leader.robot.m[0]", true},
      {"FollowerLengthZero", [](json& j) { j["follower"]["robot"]["l"][1] = 0.0; },
       "follower.robot.l[1]", true},
      {"ControlPeriodZero", [](json& j) { j["control_period"] = 0.0; }, "control_period", true},
      {"ControlPeriodNegative", [](json& j) { j["control_period"] = -0.001; }, "control_period",
       true},
      {"NegativeConstantDelay",
       [](json& j) {
         j["delay"]["forward"] = {{"type", "constant"}, {"value", -0.1}};
       },
       "delay.forward.value", true},
      {"SinesMeanBelowAmplitudes", [](json& j) { j["delay"]["backward"]["mean"] = 0.4; },
       "delay.backward.mean", true},
      {"SetsPerInputOne", [](json& j) { j["controller"]["fls"]["sets_per_input"] = 1; },
       "controller.fls.sets_per_input", true},
      {"SetsPerInputFractional", [](json& j) { j["controller"]["fls"]["sets_per_input"] = 4.5; },
       "controller.fls.sets_per_input", true},
      {"StabilityMuOne", [](json& j) { j["stability"]["mu"] = 1.0; }, "stability.mu", true},
      {"StabilityMuAboveOne", [](json& j) { j["stability"]["mu"] = 1.5; }, "stability.mu", true},
      {"VelocityRangeReversed",
       [](json& j) {
         j["controller"]["fls"]["velocity_range"] = {2.0, -2.0};
       },
       "controller.fls.velocity_range", true},
      {"VelocityRangeEmpty",
       [](json& j) {
         j["controller"]["fls"]["velocity_range"] = {1.0, 1.0};
       },
       "controller.fls.velocity_range", true},
      {"UnknownControllerType", [](json& j) { j["controller"]["type"] = "foo"; }, "controller.type",
       true},
      {"EtaModeUnknown", [](json& j) { j["controller"]["eta"]["mode"] = "sometimes"; },
       "controller.eta.mode", true},
      {"NotAnObject", [](json& j) { j["operator"] = 3; }, "operator", true},
      // Bounds (issue 10): each value here crashed, hung or allocated without bound.
      {"ConstantDelayOneBillionSeconds",
       [](json& j) {
         j["delay"]["forward"] = {{"type", "constant"}, {"value", 1e9}};
       },
       "delay.forward.value", true},
      {"DurationHuge", [](json& j) { j["duration"] = 1e300; }, "duration", false},
      {"TooManyTicks", [](json& j) { j["duration"] = 86400.0; }, "duration", false},
      {"ControlPeriodPicoseconds", [](json& j) { j["control_period"] = 1e-12; }, "control_period",
       true},
      {"OuGridTooFine",
       [](json& j) {
         j["delay"]["forward"] = {{"type", "ou"}, {"mean", 0.05}, {"sigma", 0.01},
                                  {"tau", 0.1},   {"max", 0.2},   {"dt", 1e-6}};
       },
       "delay.forward.dt", false},
      {"SinesReachBeyondTenSeconds",
       [](json& j) {
         j["delay"]["forward"] = {{"type", "sines"},
                                  {"mean", 9.0},
                                  {"terms", {{{"amplitude", 5.0}, {"omega", 1.0}}}}};
       },
       "delay.forward.type", true},
      {"SubstepsHuge", [](json& j) { j["physics_substeps"] = 100000; }, "physics_substeps", true},
      {"ThirtyThreeJoints",
       [](json& j) {
         j["leader"]["robot"] = {{"model", "planar"},
                                 {"m", std::vector<double>(33, 1.0)},
                                 {"l", std::vector<double>(33, 0.1)},
                                 {"I", std::vector<double>(33, 0.0)}};
       },
       "leader.robot.m", true},
      {"FlsSetsHuge", [](json& j) { j["controller"]["fls"]["sets_per_input"] = 1000; },
       "controller.fls.sets_per_input", true},
      {"WatchdogAnHour", [](json& j) { j["runtime"]["watchdog_timeout"] = 3600.0; },
       "runtime.watchdog_timeout", true},
      {"WallStiffnessInfinite", [](json& j) { j["environment"]["K"] = 1e300; }, "environment.K",
       true},
  };
}

class ConfigErrors : public TempDirTest, public ::testing::WithParamInterface<ErrorCase> {};

TEST_P(ConfigErrors, SimExitsTwoNamingThePath) {
  const ErrorCase& c = GetParam();
  json j = paper();
  c.edit(j);
  const std::string file = write(j);
  const CommandResult r = sim(file, "", c.short_run);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(std::string(c.path) + ": "), std::string::npos)
      << "output does not name " << c.path << ":\n"
      << r.output;
  EXPECT_FALSE(fs::exists(out_dir())) << "nothing is written for a rejected config";
}

TEST_P(ConfigErrors, LoadScenarioThrowsWithPath) {
  const ErrorCase& c = GetParam();
  json j = paper();
  c.edit(j);
  expect_config_error(write(j), {}, c.path);
}

INSTANTIATE_TEST_SUITE_P(Cases, ConfigErrors, ::testing::ValuesIn(error_cases()),
                         [](const ::testing::TestParamInfo<ErrorCase>& i) {
                           return std::string(i.param.name);
                         });

// ---------------------------------------------------------------------------------------
// File-level errors.

// 100 000 nested arrays crashed the reader (a stack overflow formatting the error).
TEST_F(SimCli, DeepNestingIsRejected) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string file = write_text(deep, "deep.json");
  CommandResult r = sim(file);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(file + ": nested deeper than 64 levels"), std::string::npos)
      << r.output;
  r = sim(kPaper, "--set delay.forward=@" + shell_quote(file));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set delay.forward: " + file + ": nested deeper"), std::string::npos)
      << r.output;
  r = sim(kPaper, "--set 'x=" + std::string(70, '[') + std::string(70, ']') + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("nested deeper"), std::string::npos) << r.output;
  // 64 levels are fine (the error is then about the unknown key, not the depth).
  r = sim(kPaper, "--set 'x=" + std::string(60, '[') + std::string(60, ']') + "'");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("x: unknown key"), std::string::npos) << r.output;
}

TEST_F(SimCli, DuplicateKeysAreRejected) {
  std::string text = paper().dump(2);
  text.insert(text.find('{') + 1, "\"duration\": 7,");
  const std::string file = write_text(text, "dup.json");
  CommandResult r = sim(file);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("the key \"duration\" appears twice"), std::string::npos) << r.output;
  expect_config_error(file, {}, file);
  // Nested: the message gives the key's path.
  const std::string profile =
      write_text(R"({"type": "constant", "value": 0.1, "value": 0.2})", "p.json");
  r = sim(kPaper, "--set delay.forward=@" + shell_quote(profile));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("the key \"value\" appears twice"), std::string::npos) << r.output;
  text = paper().dump(2);
  const size_t kb = text.find("\"kb\"");
  ASSERT_NE(kb, std::string::npos);
  text.insert(kb, "\"kd\": 1.0, ");
  r = sim(write_text(text, "dup2.json"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("the key \"controller.kd\" appears twice"), std::string::npos)
      << r.output;
}

// A directory or a device where a file belongs aborted (an uncaught ios_failure) or read
// without end (/dev/zero).
TEST_F(SimCli, OnlyRegularFilesAreRead) {
  CommandResult r = sim(dir_.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("expected the scenario file to be a regular file, it is a directory"),
            std::string::npos)
      << r.output;
  r = sim(kPaper, "--set delay.forward=@" + shell_quote(dir_.string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set delay.forward: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("it is a directory"), std::string::npos) << r.output;
  r = sim("/dev/zero");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("it is a character device"), std::string::npos) << r.output;
  r = sim(kPaper, R"(--set 'delay.forward={"type":"trace","file":"/dev/zero"}')");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("delay.forward.file: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("character device"), std::string::npos) << r.output;
  r = sim(kPaper, R"(--set 'operator.reference={"type":"replay","file":"/dev/zero"}')");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("operator.reference.file: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("character device"), std::string::npos) << r.output;
}

// The bounds hold in every command that reads a scenario, `teleop run` and the programs
// included (a delay of 1e300 s in `teleop run` relayed nothing and exited 0).
TEST_F(SimCli, BoundsHoldInEveryCommand) {
  const std::string huge_delay = R"(--set 'delay.forward={"type":"constant","value":1e300}')";
  for (const char* cmd : {"check ", "run "}) {
    const CommandResult r = run_teleop(cmd + shell_quote(kPaper) + " " + huge_delay);
    EXPECT_EQ(r.code, 2) << cmd << r.output;
    EXPECT_NE(r.output.find("delay.forward.value: expected a number in [0, 10]"),
              std::string::npos)
        << cmd << r.output;
  }
  const CommandResult r =
      teleop::testing::run_command(shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop-leader") + " --config " +
                  shell_quote(kPaper) + " --domain 7 --duration 1e300 --out " +
                  shell_quote((dir_ / "o").string()) + " 2>&1");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("duration: expected a number in (0, 86400]"), std::string::npos)
      << r.output;
}

// `teleop sim` printed "wrote …" and exited 0 when the disk was full: /dev/full stands in.
TEST_F(SimCli, AFailedWriteExitsOne) {
  for (const char* name : {"summary.json", "pd_d.csv"}) {
    const fs::path out = dir_ / (std::string("full_") + name);
    fs::create_directories(out);
    fs::create_symlink("/dev/full", out / name);
    const CommandResult r = run_teleop("sim " + shell_quote(kPaper) +
                                       " --controller pd_d --duration 0.5 --quiet --out " +
                                       shell_quote(out.string()));
    EXPECT_EQ(r.code, 1) << name << r.output;
    EXPECT_NE(r.output.find("write failed"), std::string::npos) << name << r.output;
    EXPECT_EQ(r.output.find("wrote"), std::string::npos) << name << r.output;
  }
}

TEST_F(SimCli, InvalidJsonSyntax) {
  std::string text = paper().dump(2);
  text.erase(text.rfind('}'));  // unterminated object
  const std::string file = write_text(text + ",", "scenario.json");
  const CommandResult r = sim(file);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("not valid JSON"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
  expect_config_error(file, {}, file);
}

TEST_F(SimCli, MissingFile) {
  const std::string file = (dir_ / "does_not_exist.json").string();
  const CommandResult r = sim(file);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(file + ": "), std::string::npos) << r.output;
  expect_config_error(file, {}, file);
}

// ---------------------------------------------------------------------------------------
// --set overrides.

TEST_F(SimCli, SetUnknownPathIsAnUnknownKey) {
  const CommandResult r = sim(kPaper, "--set controller.foo=1");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("controller.foo: "), std::string::npos) << r.output;
  expect_config_error(kPaper, {"controller.foo=1"}, "controller.foo");
  // A whole new branch: the unknown key is its root.
  expect_config_error(kPaper, {"bogus.deep.key=2"}, "bogus");
}

TEST_F(SimCli, SetWithoutEquals) {
  const CommandResult r = sim(kPaper, "--set controllerkd4");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set controllerkd4"), std::string::npos) << r.output;
  expect_config_error(kPaper, {"controllerkd4"}, "--set controllerkd4");
  expect_config_error(kPaper, {"=4"}, "--set =4");
}

TEST_F(SimCli, SetFromMissingFile) {
  CommandResult r = sim(kPaper, "--set @nonexistent");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set"), std::string::npos) << r.output;
  const std::string missing = (dir_ / "nonexistent.json").string();
  r = sim(kPaper, "--set " + shell_quote("delay.forward=@" + missing));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set delay.forward: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
  expect_config_error(kPaper, {"delay.forward=@" + missing}, "--set delay.forward");
}

TEST_F(SimCli, SetFromFileWithInvalidContent) {
  const std::string bad = write_text("{\"type\": \"constant\", ", "profile.json");
  expect_config_error(kPaper, {"delay.forward=@" + bad}, "--set delay.forward");
  // and a valid file is accepted, then validated like any other value
  const std::string good = write_text("{\"type\": \"constant\", \"value\": 0.25}", "good.json");
  const auto s = teleop::config::load_scenario(kPaper, {"delay.forward=@" + good});
  EXPECT_EQ(s.forward.type, "constant");
  EXPECT_EQ(s.forward.value, 0.25);
  const std::string negative = write_text("{\"type\": \"constant\", \"value\": -1}", "neg.json");
  expect_config_error(kPaper, {"delay.forward=@" + negative}, "delay.forward.value");
}

TEST_F(SimCli, SetWithMalformedValue) {
  const CommandResult r = sim(kPaper, "--set " + shell_quote("controller.kd=[1,"));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--set controller.kd"), std::string::npos) << r.output;
  // A value of the wrong type is caught by the schema, at the field.
  expect_config_error(kPaper, {"controller.kd=\"4\""}, "controller.kd");
  expect_config_error(kPaper, {"leader.q0=[1,2,3]"}, "leader.q0");
  // An index beyond an array.
  expect_config_error(kPaper, {"leader.q0.5=1"}, "leader.q0.5");
}

TEST_F(SimCli, SetAcceptsNumbersAndBareWords) {
  CommandResult r = sim(kPaper, "--set controller.kd=4");
  ASSERT_EQ(r.code, 0) << r.output;
  {
    std::ifstream in(fs::path(out_dir()) / "scenario.json");
    ASSERT_TRUE(in.good());
    const json written = json::parse(in);
    EXPECT_EQ(written["controller"]["kd"], 4);
  }
  fs::remove_all(out_dir());
  r = sim(kPaper, "--set controller.type=pd_d");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(fs::path(out_dir()) / "pd_d.csv")) << "the config's type is the default";
  EXPECT_FALSE(fs::exists(fs::path(out_dir()) / "afpd_d.csv"));
  // In-process: same overrides, the values land in the scenario.
  const auto s = teleop::config::load_scenario(
      kPaper, {"controller.kd=4", "controller.type=pd_d", "delay.forward.terms.0.amplitude=0.1"});
  EXPECT_EQ(s.controller.kd, 4.0);
  EXPECT_EQ(s.controller.type, teleop::control::ControllerType::kPdD);
  ASSERT_EQ(s.forward.terms.size(), 2u);
  EXPECT_EQ(s.forward.terms[0].amplitude, 0.1);
  EXPECT_EQ(s.backward.terms[0].amplitude, 0.2);
}

// ---------------------------------------------------------------------------------------
// Command-line errors.

TEST_F(SimCli, UnknownControllerName) {
  const CommandResult r = sim(kPaper, "--controller foo");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--controller"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("'foo'"), std::string::npos) << r.output;
  const CommandResult list = sim(kPaper, "--controller pd_d,bar");
  EXPECT_EQ(list.code, 2) << list.output;
  EXPECT_NE(list.output.find("'bar'"), std::string::npos) << list.output;
  const CommandResult ok = sim(kPaper, "--controller p_d,pd_d");
  EXPECT_EQ(ok.code, 0) << ok.output;
}

TEST_F(SimCli, BadCommandLineOptions) {
  EXPECT_EQ(sim(kPaper, "--bogus").code, 2);
  EXPECT_EQ(
      run_teleop("sim " + shell_quote(kPaper) + " --duration -1 --out " + shell_quote(out_dir()))
          .code,
      2);
  EXPECT_EQ(
      run_teleop("sim " + shell_quote(kPaper) + " --duration abc --out " + shell_quote(out_dir()))
          .code,
      2);
  EXPECT_EQ(run_teleop("sim --quiet").code, 2) << "the config argument is required";
  EXPECT_EQ(run_teleop("nonsense").code, 2);
  EXPECT_EQ(run_teleop("").code, 2) << "a subcommand is required";
}

// ---------------------------------------------------------------------------------------
// The replay reference: the CSV is found relative to the config's folder (the test's
// working directory is elsewhere), and a malformed CSV is an error at
// operator.reference.file.

json with_replay(const std::string& file) {
  json j = paper();
  j["operator"]["reference"] = {{"type", "replay"}, {"file", file}};
  return j;
}

TEST_F(SimCli, ReplayReferenceRelativeToConfigFolder) {
  ASSERT_NE(fs::current_path(), dir_);
  write_text("t,q1,q2\n0,0.4,1.2\n1,0.5,1.1\n2,0.45,1.0\n", "ref.csv");
  const std::string file = write(with_replay("ref.csv"));
  const CommandResult r = sim(file);
  EXPECT_EQ(r.code, 0) << r.output;
  const auto s = teleop::config::load_scenario(file);
  EXPECT_EQ(s.op.reference.type, "replay");
  EXPECT_EQ(fs::path(s.op.reference.file), dir_ / "ref.csv");
  // The endpoint builds a working reference from it.
  EXPECT_NO_THROW(teleop::config::make_endpoint(s, teleop::control::Role::kLeader, "pd_d"));
}

TEST_F(SimCli, ReplayReferenceWrongColumnCount) {
  write_text("t,q1\n0,0.4\n1,0.5\n", "ref.csv");
  const std::string file = write(with_replay("ref.csv"));
  const CommandResult r = sim(file);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("operator.reference.file: "), std::string::npos) << r.output;
  expect_config_error(file, {}, "operator.reference.file");
}

TEST_F(SimCli, ReplayReferenceBadRows) {
  const std::string file = write(with_replay("ref.csv"));
  // Missing CSV, a non-number, non-increasing times, and no data rows.
  expect_config_error(file, {}, "operator.reference.file");
  write_text("t,q1,q2\n0,0.4,abc\n", "ref.csv");
  expect_config_error(file, {}, "operator.reference.file");
  write_text("t,q1,q2\n0,0.4,1.2\n0,0.5,1.1\n", "ref.csv");
  expect_config_error(file, {}, "operator.reference.file");
  write_text("t,q1,q2\n", "ref.csv");
  expect_config_error(file, {}, "operator.reference.file");
  // Not vacuous: a good CSV in the same place loads.
  write_text("t,q1,q2\n0,0.4,1.2\n", "ref.csv");
  EXPECT_NO_THROW(teleop::config::load_scenario(file));
}

}  // namespace
