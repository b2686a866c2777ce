// The `teleop` command line as users and other tools rely on it: sim's output files and
// their schema, check's exit codes, --help everywhere.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

using teleop::testing::CommandResult;
using teleop::testing::TempDir;

CommandResult run(const std::string& args) { return teleop::testing::run_teleop(args); }

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

TEST(TeleopCli, HelpOnEveryCommand) {
  for (const char* sub : {"", "sim ", "check ", "report "}) {
    const CommandResult r = run(std::string(sub) + "--help");
    EXPECT_EQ(r.code, 0) << sub << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << sub << r.output;
  }
  EXPECT_EQ(run("").code, 2);            // a subcommand is required
  EXPECT_EQ(run("frobnicate").code, 2);  // unknown subcommand
}

TEST(TeleopCli, SimWritesSummaryAndCsvInTheDocumentedSchema) {
  TempDir dir;
  const CommandResult r =
      run("sim " + kPaper + " --duration 0.5 --controller pd_d,afpd_d --quiet --out " +
          dir.path().string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir.path().string() + "/summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["scenario"], "paper");
  EXPECT_DOUBLE_EQ(j["duration"].get<double>(), 0.5);
  ASSERT_EQ(j["controllers"].size(), 2u);
  for (const char* c : {"pd_d", "afpd_d"}) {
    const auto& m = j["controllers"][c];
    for (const char* k :
         {"rms_tracking_error", "rms_delayed_tracking_error", "max_abs_energy_error",
          "final_energy_error", "rms_energy_error", "final_follower_energy", "final_leader_energy",
          "max_contact_force", "wall_time_s"})
      EXPECT_TRUE(m.contains(k) && m[k].is_number()) << c << " " << k;
    for (const char* dir_name : {"forward", "backward"})
      for (const char* k : {"bound", "d_max", "ddot_max", "satisfied"})
        EXPECT_TRUE(j["stability"][c][dir_name].contains(k)) << c << " " << dir_name << " " << k;
    std::ifstream csv(dir.path().string() + "/" + c + ".csv");
    std::string header;
    std::getline(csv, header);
    EXPECT_EQ(header,
              "t,ql_1,ql_2,dql_1,dql_2,qf_1,qf_2,dqf_1,dqf_2,ql_rx_1,ql_rx_2,qf_rx_1,qf_rx_2,"
              "taul_1,taul_2,tauf_1,tauf_2,fe,fe_meas,d_fwd,d_bwd,e_follower,e_leader,xil_1,"
              "xil_2,xif_1,xif_2");
    size_t rows = 0;
    for (std::string line; std::getline(csv, line);) ++rows;
    EXPECT_EQ(rows, 501u);  // ticks 0..K with K = 0.5 s / 1 ms
  }
}

TEST(TeleopCli, CheckFailsOnThePapersOwnDelayAndSaysWhy) {
  const CommandResult r = run("check " + kPaper);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("1.5510"), std::string::npos) << r.output;  // afpd_d bound
  EXPECT_NE(r.output.find("mu"), std::string::npos) << r.output;      // max |d'| 0.7 > 0.5
}

TEST(TeleopCli, CheckPassesWhenEveryConditionHolds) {
  // Smaller, slower delay variation: d_max = 1.0 + 0.1 = 1.1 s < 1.551 s, max|d'| = 0.2.
  const CommandResult r = run("check " + kPaper +
                              " --set delay.forward.terms.0.amplitude=0.1 --set "
                              "delay.forward.terms.1.amplitude=0 --set "
                              "delay.backward.terms.0.amplitude=0.1 --set "
                              "delay.backward.terms.1.amplitude=0");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("all conditions hold"), std::string::npos) << r.output;
  // d_max = 1.16 s is below every controller's bound (the smallest, P+d's, is 1.2 s).
  EXPECT_EQ(run("check " + kPaper +
                " --controller all --set delay.forward.mean=1.15 --set "
                "delay.forward.terms.0.amplitude=0.01 --set delay.forward.terms.1.amplitude=0 "
                "--set delay.backward.mean=1.15 --set delay.backward.terms.0.amplitude=0.01 "
                "--set delay.backward.terms.1.amplitude=0")
                .code,
            0);
  // A delay above the P+d bound (1.2 s) fails for p_d only.
  const CommandResult p =
      run("check " + kPaper +
          " --controller p_d --set delay.forward.mean=1.3 --set "
          "delay.forward.terms.0.amplitude=0 --set delay.forward.terms.1.amplitude=0");
  EXPECT_EQ(p.code, 1) << p.output;
  EXPECT_NE(p.output.find("d_max"), std::string::npos) << p.output;
}

TEST(TeleopCli, SimStopsAndSaysSoWhenTheIntegrationDiverges) {
  // Four light links (distal inertia ~0.007 kg·m²) under the paper's damping k_d + B = 30:
  // the 5-sub-step RK4 is unstable within a few ticks; with 50 sub-steps it is not.
  std::string sets;
  for (const char* side : {"leader", "follower"}) {
    const std::string p = std::string(" --set ") + side;
    sets += p + ".robot.model=planar" + p + ".robot.m=[0.075,0.075,0.075,0.075]" + p +
            ".robot.l=[0.15,0.15,0.15,0.15]" + p + ".robot.I=[0.005,0.005,0.005,0.005]" + p +
            ".q0=[0.2,0.2,0.2,0.2]" + p +
            // Motors at the default 50 N·m limit would hold the oscillation bounded.
            ".robot.max_torque=1e6";
  }
  sets +=
      " --set operator.reference.offset=[0.2,0.2,0.2,0.2] --set "
      "operator.reference.amplitude=[0.1,0.1,0.1,0.1] --set environment.position=0.3";
  TempDir dir;
  const std::string base = "sim " + kPaper + " --controller pd_d --duration 0.5 --quiet --out " +
                           dir.path().string() + sets;
  const CommandResult bad = run(base);
  EXPECT_EQ(bad.code, 1) << bad.output;
  EXPECT_NE(bad.output.find("diverged"), std::string::npos) << bad.output;
  std::ifstream in(dir.path() / "summary.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["controllers"]["pd_d"].contains("diverged_at")) << j.dump();
  const CommandResult ok = run(base + " --set physics_substeps=50");
  EXPECT_EQ(ok.code, 0) << ok.output;
}

// The Franka cutting experiment (docs/control.md, "Theorem 1 and the Panda"): with its gains
// (k_d = 2, k_b = 400, B = 6) eq. (18)'s first term is (k_d + B − k_b)/k_b = −0.98 and every
// bound negative; with (k_d + B)/k_b = 1.2 (k_b = 200, B = 238) the bounds are 0.152 s (P+d)
// and 0.160 s, above the 0.1 s delay, and Theorem 1 holds for all five.
TEST(TeleopCli, CheckOnThePandaExperimentFailsWithItsGainsAndHoldsWithSlowerOnes) {
  const std::string panda = std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json";
  const CommandResult a = run("check " + panda + " --controller all");
  EXPECT_EQ(a.code, 1) << a.output;
  EXPECT_NE(a.output.find("bound -0.7880 s"), std::string::npos) << a.output;  // p_d
  EXPECT_NE(a.output.find("not positive"), std::string::npos) << a.output;
  const CommandResult b =
      run("check " + panda + " --controller all --set controller.kb=200 --set controller.B=238");
  EXPECT_EQ(b.code, 0) << b.output;
  EXPECT_NE(b.output.find("bound 0.1520 s"), std::string::npos) << b.output;  // p_d
  EXPECT_NE(b.output.find("bound 0.1600 s"), std::string::npos) << b.output;  // the others
}

// The baselines rest on passivity (docs/control.md, "Wave variables", "TDPA"): the paper's
// sines delays (max |d'| 0.7) are covered for `wave` only with its variable-delay gain, and
// for `tdpa` only with its passivity controller; a constant delay without the gain is.
TEST(TeleopCli, CheckClaimsPassivityOnlyWhereTheConfiguredBaselineHasIt) {
  const CommandResult gain = run("check " + kPaper + " --controller wave");
  EXPECT_EQ(gain.code, 0) << gain.output;
  EXPECT_NE(gain.output.find("holds (|d'| < 1)"), std::string::npos) << gain.output;
  const CommandResult off =
      run("check " + kPaper + " --controller wave --set controller.wave.delay_gain=off");
  EXPECT_EQ(off.code, 1) << off.output;
  EXPECT_EQ(off.output.find("holds (|d'| < 1)"), std::string::npos) << off.output;
  EXPECT_NE(off.output.find("FAILS: the delay is not constant"), std::string::npos) << off.output;
  EXPECT_NE(off.output.find("gain is off"), std::string::npos) << off.output;
  const std::string constant =
      " --set 'delay.forward={\"type\":\"constant\",\"value\":0.4}'"
      " --set 'delay.backward={\"type\":\"constant\",\"value\":0.4}'";
  const CommandResult off_constant =
      run("check " + kPaper + " --controller wave --set controller.wave.delay_gain=off" + constant);
  EXPECT_EQ(off_constant.code, 0) << off_constant.output;
  EXPECT_NE(off_constant.output.find("holds (constant delay)"), std::string::npos)
      << off_constant.output;
  EXPECT_EQ(run("check " + kPaper + " --controller tdpa").code, 0);
  const CommandResult observers = run("check " + kPaper +
                                      " --controller tdpa --set "
                                      "controller.tdpa.passivity_controller=off" +
                                      constant);
  EXPECT_EQ(observers.code, 1) << observers.output;
  EXPECT_NE(observers.output.find("passivity is not enforced"), std::string::npos)
      << observers.output;
  // On the one-joint loop the exact boundary is P/PD+d's: not claimed for the baselines.
  const CommandResult loop = run("check " + std::string(TELEOP_SOURCE_DIR) +
                                 "/config/exact_one_link.json --controller wave");
  EXPECT_EQ(loop.code, 0) << loop.output;
  EXPECT_NE(loop.output.find("wave is not the P/PD+d loop: it rests on passivity"),
            std::string::npos)
      << loop.output;
}

TEST(TeleopCli, CheckRejectsBadInputWithExitTwo) {
  EXPECT_EQ(run("check " + kPaper + " --controller nope").code, 2);
  EXPECT_EQ(run("check /nonexistent.json").code, 2);
}

// Every program and subcommand reports an error as one stderr line "<program>: <message>"
// and its exit code (docs/usage.md, "Exit codes"; common/src/runtime/run_main.hpp). Stdout is
// dropped.
CommandResult run_stderr(const std::string& program, const std::string& args) {
  const std::string bin = teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/" + program);
  return teleop::testing::run_command("{ " + bin + " " + args + " 2>&3 >/dev/null; } 3>&1");
}

TEST(TeleopCli, ErrorsAreOneLineNamingTheProgramWithTheirExitCode) {
  TempDir dir;
  const std::string out = " --out " + dir.path().string();
  const std::string bad_kd = " --set controller.kd=-1";
  struct Case {
    std::string program, args;
    int code;
    std::string line;  // the start of the one line
  };
  const std::vector<Case> cases = {
      {"teleop", "check " + kPaper + bad_kd, 2,
       "teleop check: " + kPaper + ": controller.kd: expected"},
      {"teleop", "sim " + kPaper + bad_kd + " --quiet" + out, 2,
       "teleop sim: " + kPaper + ": controller.kd: expected"},
      {"teleop", "sweep --shard 5/2 " + kPaper, 2,
       "teleop sweep: --shard: expected K/N with 1 <= K <= N <= 100000, got '5/2'"},
      {"teleop", "sweep merge" + out + "/m /nonexistent", 2,
       "teleop sweep merge: /nonexistent: no sweep.json (not a sweep directory)"},
      {"teleop", "check " + kPaper + " --plugin /nonexistent.so", 2,
       "teleop check: --plugin: plugin /nonexistent.so: "},
      {"teleop", "report " + dir.path().string(), 2, "teleop report: "},
      // The credentials are teleop pki's output: a SecurityError there is a failed run.
      {"teleop", "pki renew " + dir.path().string() + " leader-0", 1, "teleop pki renew: "},
      {"teleop-leader", "--config " + kPaper + bad_kd + " --domain 0" + out, 2,
       "teleop-leader: " + kPaper + ": controller.kd: expected"},
      {"teleop-follower", "--config " + kPaper + bad_kd + " --domain 0" + out, 2,
       "teleop-follower: " + kPaper + ": controller.kd: expected"},
      {"teleop-channel", "--config " + kPaper + bad_kd + " --domain 0" + out, 2,
       "teleop-channel: " + kPaper + ": controller.kd: expected"},
      // The programs' loaders (runtime/program.hpp) throw; run_main prints the one line.
      {"teleop-leader", "--config " + kPaper + " --domain 0 --cpus x" + out, 2,
       "teleop-leader: --cpus x: expected a CPU list"},
      {"teleop-follower", "--config " + kPaper + " --domain 0 --plugin /nonexistent.so" + out, 2,
       "teleop-follower: --plugin: plugin /nonexistent.so: "},
      {"teleop-channel", "--config " + kPaper + " --domain 0 --out " + kPaper + "/out", 2,
       "teleop-channel: --out " + kPaper + "/out: "},
      {"teleop-channel", "--config " + kPaper + " --domain 0 --pair 1 --pair-set 3:seed=1" + out, 2,
       "teleop-channel: --pair-set 3:seed=1: pair 3 is not relayed"},
      {"teleop-device", "--role follower " + kPaper + bad_kd + " --domain 0" + out, 2,
       "teleop-device: " + kPaper + ": controller.kd: expected"},
      {"teleop-device", "--role leader --config " + kPaper + " " + kPaper + "x --domain 0" + out, 2,
       "teleop-device: the scenario given twice"},
  };
  for (const Case& c : cases) {
    const CommandResult r = run_stderr(c.program, c.args);
    EXPECT_EQ(r.code, c.code) << c.program << " " << c.args << "\n" << r.output;
    EXPECT_EQ(r.output.rfind(c.line, 0), 0u) << c.program << " " << c.args << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
}

// Bad credentials are found before the participant: after the transport's progress line,
// the one error line, exit 3 (make_program_bus throws, run_main prints).
TEST(TeleopCli, ProgramsRefuseMissingCredentialsWithExitThree) {
  TempDir dir;
  const std::string pki = (dir.path() / "no-pki").string();
  // The loopback configuration passes the transport check; no participant is created.
  ::setenv("CYCLONEDDS_URI", "file://" TELEOP_SOURCE_DIR "/config/dds/loopback.xml", 1);
  for (const char* program : {"teleop-leader", "teleop-follower", "teleop-channel"}) {
    const CommandResult r =
        run_stderr(program, "--config " + kPaper + " --domain 0 --match-timeout 1 --out " +
                                dir.path().string() + " --security " + pki);
    EXPECT_EQ(r.code, 3) << program << "\n" << r.output;
    const std::string line =
        std::string(program) + ": DDS Security: " + pki + "/identity_ca.pem: missing";
    EXPECT_NE(r.output.find("\n" + line), std::string::npos) << program << "\n" << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 2) << r.output;
  }
}

// The three programs' --help through run_main: exit 0, the usage named after the program
// (not the path it was started by), and a refused option exit 2.
TEST(TeleopCli, ProgramsHelpNamesTheProgram) {
  for (const char* program : {"teleop-leader", "teleop-follower", "teleop-channel"}) {
    const std::string bin =
        teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/" + program);
    CommandResult r = teleop::testing::run_command(bin + " --help");
    EXPECT_EQ(r.code, 0) << program << "\n" << r.output;
    EXPECT_NE(r.output.find("Usage: " + std::string(program) + " [OPTIONS]"), std::string::npos)
        << r.output;
    r = teleop::testing::run_command(bin + " --no-such-option");
    EXPECT_EQ(r.code, 2) << program << "\n" << r.output;
  }
}

}  // namespace
