// `teleop run`'s plan (tools/run_plan.hpp): the scenario as the programs will see it, the
// folders and files of a run, and each process's command line, without starting anything.
// The argument lists are the ones the programs parse (docs/usage.md, "By hand").
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "run_plan.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::tools::make_run_plan;
using teleop::tools::parse_transport_spec;
using teleop::tools::ProcessSpec;
using teleop::tools::RunContext;
using teleop::tools::RunOptions;
using teleop::tools::RunPlan;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";
using Args = std::vector<std::string>;

RunContext context(const std::string& transport) {
  RunContext ctx;
  ctx.bin = "/opt/teleop/bin";
  ctx.domain = 42;
  ctx.start_at_ns = 1'700'000'000'123'456'789;
  ctx.transports = parse_transport_spec(transport);
  return ctx;
}

RunPlan plan_for(const RunOptions& o, const RunContext& ctx) {
  const teleop::config::Scenario s =
      teleop::config::load_scenario(o.config, teleop::tools::scenario_overrides(o));
  return make_run_plan(o, s, ctx);
}

// Two pairs, a mixed run (leader on Fast DDS), --controller, --duration, --set, --cpus,
// --rx-priority: every process's program, log and arguments.
TEST(RunPlan, TwoPairsOfAMixedRunGetTheirOwnTransportFoldersAndPairs) {
  RunOptions o;
  o.config = kPaper;
  o.controller = "pd_d";
  o.duration = 3;
  o.sets = {"delay.forward.mean=0.5"};
  o.pairs = 2;
  o.out = "/tmp/r";
  o.cpus = "0";
  o.rx_priority = 81;
  const RunPlan plan = plan_for(o, context("leader=fastdds,channel=cyclonedds"));
  EXPECT_EQ(plan.scenario.controller_type, "pd_d");
  EXPECT_EQ(plan.scenario.duration, 3.0);
  const Args common{"--config",   kPaper,
                    "--set",      "delay.forward.mean=0.5",
                    "--set",      "controller.type=pd_d",
                    "--domain",   "42",
                    "--start-at", "1700000000123456789",
                    "--duration", "3",
                    "--quiet",    "--cpus",
                    "0",          "--rx-priority",
                    "81"};
  auto with = [&](Args tail) {
    Args a = common;
    a.insert(a.end(), tail.begin(), tail.end());
    return a;
  };
  const std::vector<ProcessSpec>& p = plan.processes;
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[0].role, "channel");
  EXPECT_EQ(p[0].program, fs::path("/opt/teleop/bin/teleop-channel"));
  EXPECT_EQ(p[0].log, fs::path("/tmp/r/channel.log"));
  EXPECT_EQ(p[0].args,
            with({"--transport", "cyclonedds", "--out", "/tmp/r", "--pair", "0", "--pair", "1"}));
  const char* roles[] = {"follower", "leader"};
  for (std::uint32_t pair = 0; pair < 2; ++pair)
    for (int r = 0; r < 2; ++r) {
      const ProcessSpec& s = p[1 + 2 * pair + static_cast<std::uint32_t>(r)];
      const std::string role = roles[r];
      SCOPED_TRACE(role + " " + std::to_string(pair));
      EXPECT_EQ(s.role, role);
      EXPECT_EQ(s.pair, pair);
      EXPECT_EQ(s.program, fs::path("/opt/teleop/bin/teleop-" + role));
      EXPECT_EQ(s.log, fs::path("/tmp/r/" + role + "-" + std::to_string(pair) + ".log"));
      EXPECT_EQ(s.args,
                with({"--transport", role == "leader" ? "fastdds" : "cyclonedds", "--out",
                      "/tmp/r/pair-" + std::to_string(pair), "--pair", std::to_string(pair)}));
    }
  EXPECT_EQ(plan.layout.scenario_files(),
            (std::vector<fs::path>{"/tmp/r/scenario.json", "/tmp/r/pair-0/scenario.json",
                                   "/tmp/r/pair-1/scenario.json"}));
  const std::vector<fs::path> stale = plan.layout.stale_files("pd_d");
  for (const fs::path& f : {fs::path("/tmp/r/pair-1/pd_d.csv"), fs::path("/tmp/r/channel.json"),
                            fs::path("/tmp/r/pair-0/leader.csv"), fs::path("/tmp/r/summary.json")})
    EXPECT_NE(std::find(stale.begin(), stale.end(), f), stale.end()) << f;
}

// One pair, the defaults: DIR = out/<scenario>-run, logs <role>.log, no --cpus/--rx-priority,
// the config's duration and controller; a PKI directory reaches every program.
TEST(RunPlan, OnePairWithSecurityAndTheConfigsOwnDuration) {
  RunOptions o;
  o.config = kPaper;
  RunContext ctx = context("fastdds");
  ctx.security_dir = "/tmp/pki";
  const RunPlan plan = plan_for(o, ctx);
  const fs::path out = fs::path("out") / (plan.scenario.name + "-run");
  EXPECT_EQ(plan.layout.out, out);
  EXPECT_EQ(plan.layout.pair_dirs, std::vector<fs::path>{out});
  EXPECT_EQ(plan.layout.scenario_files(), std::vector<fs::path>{out / "scenario.json"});
  ASSERT_EQ(plan.processes.size(), 3u);
  char duration[64];
  std::snprintf(duration, sizeof duration, "%.17g", plan.scenario.duration);
  const Args common{
      "--config",   kPaper,   "--domain",  "42",         "--start-at", "1700000000123456789",
      "--duration", duration, "--quiet",   "--security", "/tmp/pki",   "--transport",
      "fastdds",    "--out",  out.string()};
  Args channel = common;
  channel.insert(channel.end(), {"--pair", "0"});
  EXPECT_EQ(plan.processes[0].args, channel);
  EXPECT_EQ(plan.processes[0].log, out / "channel.log");
  for (int i : {1, 2}) {
    Args a = common;
    a.insert(a.end(), {"--pair", "0"});
    EXPECT_EQ(plan.processes[i].args, a) << plan.processes[i].role;
    EXPECT_EQ(plan.processes[i].log, out / (plan.processes[i].role + ".log"));
  }
}

// --duration and --controller become --set overrides for the scenario; the programs get the
// duration as --duration only, with every digit.
TEST(RunPlan, OverridesCarryControllerAndDurationExactly) {
  RunOptions o;
  o.sets = {"a=1"};
  o.controller = "afpd_d";
  o.duration = 0.1;
  EXPECT_EQ(teleop::tools::scenario_overrides(o),
            (Args{"a=1", "controller.type=afpd_d", "duration=0.10000000000000001"}));
}

// --record: `teleop record` first (its readers match before t = 0), on the domain and the
// channel's transport, every pair, the run's PKI, into DIR/run.mcap; the programs unchanged.
TEST(RunPlan, RecordStartsTheRecorderFirstOnTheChannelsTransport) {
  RunOptions o;
  o.config = kPaper;
  o.pairs = 2;
  o.out = "/tmp/r";
  RunContext ctx = context("leader=fastdds,channel=fastdds");
  ctx.security_dir = "/tmp/pki";
  const RunPlan without = plan_for(o, ctx);
  o.record = true;
  const RunPlan plan = plan_for(o, ctx);
  ASSERT_EQ(plan.processes.size(), 6u);
  const ProcessSpec& rec = plan.processes[0];
  EXPECT_EQ(rec.role, "recorder");
  EXPECT_TRUE(rec.auxiliary);
  EXPECT_EQ(rec.program, fs::path("/opt/teleop/bin/teleop"));
  EXPECT_EQ(rec.log, fs::path("/tmp/r/recorder.log"));
  EXPECT_EQ(rec.args, (Args{"record", "--domain", "42", "--transport", "fastdds", "--out",
                            "/tmp/r/run.mcap", "--ros-namespace", "/teleop", "--rt-priority", "10",
                            "--pair", "0", "--pair", "1", "--security", "/tmp/pki"}));
  o.recorder_priority = 0;  // --recorder-priority 0: normal scheduling
  const std::vector<std::string> normal = plan_for(o, ctx).processes[0].args;
  EXPECT_EQ(std::find(normal.begin(), normal.end(), "--rt-priority")[1], "0");
  for (std::size_t i = 0; i < without.processes.size(); ++i) {
    EXPECT_EQ(plan.processes[i + 1].args, without.processes[i].args);
    EXPECT_FALSE(plan.processes[i + 1].auxiliary);
  }
  const auto stale = plan.layout.stale_files("afpd_d", true);
  EXPECT_NE(std::find(stale.begin(), stale.end(), fs::path("/tmp/r/run.mcap")), stale.end());
  const auto kept = plan.layout.stale_files("afpd_d");
  EXPECT_EQ(std::find(kept.begin(), kept.end(), fs::path("/tmp/r/run.mcap")), kept.end());
}

TEST(RunPlan, TransportSpecNamesEachRoleOrAll) {
  const auto all = parse_transport_spec("fastdds");
  EXPECT_EQ(all.at("leader"), "fastdds");
  EXPECT_EQ(all.at("channel"), "fastdds");
  EXPECT_EQ(all.at("follower"), "fastdds");
  const auto mixed = parse_transport_spec("follower=fastdds");
  EXPECT_EQ(mixed.at("leader"), "cyclonedds");
  EXPECT_EQ(mixed.at("follower"), "fastdds");
  for (const char* bad : {"opensplice", "robot=fastdds", "leader=fastdds,leader=cyclonedds",
                          "leader=zenoh", "leader"})
    EXPECT_THROW(parse_transport_spec(bad), std::invalid_argument) << bad;
}

}  // namespace

namespace {

// --device both: teleop-device --role SIDE before each endpoint, on its endpoint's transport
// unless --transport names device-<side>; the endpoints get --device external; every program
// gets the device keys as --set, so that DIR/scenario.json models the boundary too.
TEST(RunPlan, DeviceBothStartsTeleopDeviceBesideEachExternalEndpoint) {
  RunOptions o;
  o.config = kPaper;
  o.out = "/tmp/d";
  o.device = "both";
  const RunPlan plan = plan_for(o, context("leader=fastdds,device-follower=fastdds"));
  EXPECT_TRUE(plan.scenario.device.leader_external);
  EXPECT_TRUE(plan.scenario.device.follower_external);
  ASSERT_EQ(plan.processes.size(), 5u);
  const std::vector<std::string> roles{"channel", "device-follower", "follower", "device-leader",
                                       "leader"};
  for (std::size_t i = 0; i < roles.size(); ++i) EXPECT_EQ(plan.processes[i].role, roles[i]);
  const auto has = [](const Args& a, const Args& seq) {
    return std::search(a.begin(), a.end(), seq.begin(), seq.end()) != a.end();
  };
  for (const ProcessSpec& p : plan.processes) {
    SCOPED_TRACE(p.role);
    EXPECT_TRUE(has(p.args, {"--set", "device.leader=external"}));
    EXPECT_TRUE(has(p.args, {"--set", "device.follower=external"}));
  }
  const ProcessSpec& df = plan.processes[1];
  EXPECT_EQ(df.program, fs::path("/opt/teleop/bin/teleop-device"));
  EXPECT_EQ(df.log, fs::path("/tmp/d/device-follower.log"));
  EXPECT_TRUE(has(df.args, {"--transport", "fastdds"}));
  EXPECT_TRUE(has(df.args, {"--out", "/tmp/d", "--pair", "0", "--role", "follower"}));
  EXPECT_TRUE(has(plan.processes[3].args, {"--transport", "fastdds"}));  // the leader's
  EXPECT_TRUE(has(plan.processes[3].args, {"--role", "leader"}));
  EXPECT_TRUE(has(plan.processes[2].args, {"--transport", "cyclonedds"}));
  for (int i : {2, 4}) {
    EXPECT_EQ(plan.processes[i].args.back(), "external");
    EXPECT_EQ(plan.processes[i].args[plan.processes[i].args.size() - 2], "--device");
  }
  const auto stale = plan.layout.stale_files("afpd_d");
  EXPECT_NE(std::find(stale.begin(), stale.end(), fs::path("/tmp/d/leader-device.json")),
            stale.end());
}

// --device follower: one device; without --device nothing changes.
TEST(RunPlan, DeviceFollowerStartsOneDeviceAndNoDeviceNone) {
  RunOptions o;
  o.config = kPaper;
  o.device = "follower";
  const RunPlan one = plan_for(o, context("cyclonedds"));
  ASSERT_EQ(one.processes.size(), 4u);
  EXPECT_EQ(one.processes[1].role, "device-follower");
  EXPECT_FALSE(one.scenario.device.leader_external);
  o.device.clear();
  EXPECT_EQ(plan_for(o, context("cyclonedds")).processes.size(), 3u);
}

TEST(RunPlan, TransportSpecNamesTheDevicesOnlyByTheirRoles) {
  const auto m = parse_transport_spec("device-leader=fastdds");
  EXPECT_EQ(m.at("device-leader"), "fastdds");
  EXPECT_EQ(m.at("leader"), "cyclonedds");
  EXPECT_EQ(m.count("device-follower"), 0u);
  EXPECT_THROW(parse_transport_spec("device=fastdds"), std::invalid_argument);
}

}  // namespace
