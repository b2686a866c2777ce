// Runs across the device boundary (issue 24; docs/devices.md): teleop-device at one or both
// ends, the endpoints with their device external, over loopback DDS.
//   - five processes (teleop run --device both) equal `teleop sim` with the boundary modelled
//     (the run's scenario.json has the device keys set) within 3 % rms tracking error, on
//     Cyclone DDS, on Fast DDS and with the vendors mixed;
//   - the endpoint killed mid-run: the device holds within device.command_timeout and its
//     summary says when;
//   - a device that never appears: the endpoint exits with the no-peer code naming the topic;
//   - forged commands (wrong size, NaN, other joint names, a second sender; device_injector)
//     are rejected and counted by reason and never applied;
//   - under DDS Security the devices run with their own identities (teleop pki init).

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>
#include <vector>

#include "runtime_test_support.hpp"

namespace {

using teleop::testing::Csv;
using teleop::testing::json;
using teleop::testing::kBin;
using teleop::testing::kHaveFastDds;
using teleop::testing::kPaper;
using teleop::testing::Process;
using teleop::testing::read_csv;
using teleop::testing::read_json;
using teleop::testing::realtime_now_ns;
using teleop::testing::RuntimeTest;

struct BoundaryCase {
  const char* transport;  // teleop run --transport
  const char* name;
};
void PrintTo(const BoundaryCase& c, std::ostream* os) { *os << c.transport; }
class BoundaryEquivalence : public RuntimeTest,
                            public ::testing::WithParamInterface<BoundaryCase> {};

// The paper scenario through five processes equals teleop sim of the same scenario, whose
// device keys make it model the boundary (one tick of delay, the whole torque held). With
// controller.B = 1: the paper's k_d + B = 30 N·m·s/rad is beyond what a command held and
// delayed by one tick keeps stable (λ_min(M)/h: 11 at the leader, about 23 at the follower;
// docs/control.md, "Gains behind the device boundary"), and its 6-tick limit cycle at the
// torque limits, in teleop sim as in a run, leaves no trajectory to compare (the two drift
// apart at the first late sample). k_d + B = 6 is 0.54 of the leader's bound for one tick
// and 0.88 of the one for two (0.618·11): a command that comes a tick late (a loaded
// machine) does not start an oscillation either; with B = 4 (0.82 of the one-tick bound) a
// loaded run clipped the leader's torque in 50 ticks.
TEST_P(BoundaryEquivalence, FiveProcessRunMatchesTeleopSimWithTheBoundaryModelled) {
  const std::string transport = GetParam().transport;
  if (transport != "cyclonedds" && !kHaveFastDds)
    GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  const auto run = teleop::testing::run_teleop(
      "run " + kPaper + " --controller afpd_d --duration 8 --set controller.B=1 --device both " +
      "--domain " + std::to_string(domain) + " --transport " + transport + " --out " + out +
      "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  const json scenario = read_json(out + "/run/scenario.json");
  EXPECT_EQ(scenario["device"]["leader"], "external") << scenario.dump();
  EXPECT_EQ(scenario["device"]["follower"], "external") << scenario.dump();
  const auto sim = teleop::testing::run_teleop("sim " + out +
                                               "/run/scenario.json --controller afpd_d "
                                               "--duration 8 --quiet --out " +
                                               out + "/sim");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const json a = read_json(out + "/sim/summary.json")["controllers"]["afpd_d"];
  const json b = read_json(out + "/run/summary.json")["controllers"]["afpd_d"];
  for (const char* m : {"rms_tracking_error", "rms_delayed_tracking_error"}) {
    const double x = a[m].get<double>(), y = b[m].get<double>();
    EXPECT_NEAR(y, x, 0.03 * x) << m;
  }
  // Both devices ran the whole run on commands: none rejected, no hold after the first. The
  // endpoint sends one command per tick that took a new state: a state later than phase·h
  // (Fast DDS on a loaded machine: 7 % of them, measured) is taken with the next one, one
  // command for both.
  const json devices = read_json(out + "/run/summary.json")["runtime"]["devices"];
  for (const char* side : {"leader", "follower"}) {
    SCOPED_TRACE(side);
    const json& d = devices[side];
    ASSERT_TRUE(d.is_object()) << devices.dump();
    EXPECT_EQ(d["first_tick"], 0);
    EXPECT_GT(d["commands"]["accepted"].get<double>(), 0.85 * d["ticks"].get<double>());
    EXPECT_EQ(d["commands"]["rejected"]["total"], 0) << d["commands"].dump();
    EXPECT_EQ(d["hold"]["entries"], 0) << d["hold"].dump();
    EXPECT_LT(d["commands"]["latency_us"]["p50"].get<double>(), 1000.0) << d["commands"].dump();
  }
  EXPECT_NE(run.output.find("device leader"), std::string::npos) << run.output;
  // Stable: no torque clipped on either side, as in the model.
  const json sat = read_json(out + "/run/summary.json")["controllers"]["afpd_d"]["saturation"];
  EXPECT_EQ(sat["follower"]["torque_ticks"], 0) << sat.dump();
  EXPECT_EQ(sat["leader"]["torque_ticks"], 0) << sat.dump();
}

INSTANTIATE_TEST_SUITE_P(
    PaperScenario, BoundaryEquivalence,
    ::testing::Values(BoundaryCase{"cyclonedds", "CycloneDds"}, BoundaryCase{"fastdds", "FastDds"},
                      BoundaryCase{"leader=fastdds,channel=cyclonedds,follower=fastdds,"
                                   "device-leader=cyclonedds,device-follower=cyclonedds",
                                   "EndpointsFastDdsDevicesCyclone"}),
    [](const ::testing::TestParamInfo<BoundaryCase>& i) { return std::string(i.param.name); });

// Both devices of a secure run on their own identities (device-<side>-0), commanded nearly every
// tick, never held.
void expect_devices_on_their_identities(const json& rt) {
  for (const char* side : {"leader", "follower"}) {
    SCOPED_TRACE(side);
    const json& d = rt["devices"][side];
    EXPECT_EQ(d["security"]["identity"], std::string("device-") + side + "-0") << d.dump();
    EXPECT_GT(d["commands"]["accepted"].get<double>(), 0.95 * d["ticks"].get<double>());
    EXPECT_EQ(d["hold"]["entries"], 0) << d["hold"].dump();
  }
}

class DeviceRun : public RuntimeTest {
 protected:
  // teleop-device for `side`, on the run's common arguments.
  Process device(const std::string& side, double duration, const std::vector<std::string>& sets) {
    return start("teleop-device", out, duration, sets, {"--role", side}, side + "-device");
  }
};

// Under DDS Security (a throw-away PKI of teleop pki init): each device runs with its own
// identity, granted its side's rt/ topics only, and the endpoints' grants hold the other end.
TEST_F(DeviceRun, SecureFiveProcessRunUsesTheDeviceIdentities) {
  const auto run = teleop::testing::run_teleop(
      "run " + kPaper + " --duration 3 --set controller.B=1 --device both --secure --domain " +
      std::to_string(domain) + " --out " + out + "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  expect_devices_on_their_identities(read_json(out + "/run/summary.json")["runtime"]);
}

// A PKI issued for another device namespace (teleop pki init --device-namespace): a secure
// five-process run in that namespace works on it, every device on its own identity; the same
// PKI refuses a run in the default namespace (the endpoints' grants name /lab/cell_1's topics).
TEST_F(DeviceRun, SecureFiveProcessRunInAnotherNamespaceUsesItsOwnPermissions) {
  const std::string pki = out + "/pki";
  const auto init =
      teleop::testing::run_teleop("pki init " + pki + " --device-namespace /lab/cell_1");
  ASSERT_EQ(init.code, 0) << init.output;
  const std::string common = "run " + kPaper + " --duration 3 --set controller.B=1 --device both " +
                             "--security " + pki + " --domain " + std::to_string(domain);
  const auto run = teleop::testing::run_teleop(
      common + " --set 'device.namespace=\"/lab/cell_1\"' " + "--out " + out + "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_EQ(read_json(out + "/run/scenario.json")["device"]["namespace"], "/lab/cell_1");
  expect_devices_on_their_identities(read_json(out + "/run/summary.json")["runtime"]);
  const auto wrong = teleop::testing::run_teleop(common + " --out " + out + "/wrong");
  EXPECT_NE(wrong.code, 0) << wrong.output;
  EXPECT_NE(wrong.output.find("rt/teleop/pair0/"), std::string::npos) << wrong.output;
}

// The follower endpoint killed (SIGKILL) 2 s into the run: its device stops getting commands
// and holds device.command_timeout later; it runs to its end and says when in its summary.
TEST_F(DeviceRun, KillingTheEndpointMakesTheDeviceHoldWithinItsTimeout) {
  const std::vector<std::string> sets{"device.follower=external"};
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, 4.0, sets);
  Process d = device("follower", 4.0, sets);
  Process f = start("teleop-follower", out, 4.0, sets);
  Process l = start("teleop-leader", out, 4.0, sets);
  std::this_thread::sleep_until(
      std::chrono::system_clock::time_point(std::chrono::nanoseconds(start_at + 2'000'000'000)));
  f.signal(SIGKILL);
  EXPECT_EQ(d.wait(30.0), 0) << d.log();
  l.wait(30.0);
  c.wait(30.0);
  const json j = read_json(out + "/follower-device.json");
  const json& hold = j["hold"];
  ASSERT_EQ(hold["entries"], 1) << j.dump(2);
  const json& e = hold["episodes"][0];
  const double from = e["from_s"].get<double>(), last = e["last_command_s"].get<double>();
  EXPECT_NEAR(from, 2.0, 0.1) << hold.dump();
  EXPECT_LE(from - last, 0.020 + 0.002) << hold.dump();  // command_timeout and a tick
  EXPECT_GT(from - last, 0.020 - 0.002) << hold.dump();
  EXPECT_TRUE(e["to_s"].is_null()) << hold.dump();
  EXPECT_EQ(j["operating_state"]["at_end"], "DISABLED");
  // The log: held from then on, PAUSED.
  const Csv csv = read_csv(out + "/follower-device.csv");
  ASSERT_GT(csv.rows.size(), 3000u);
  for (size_t r = 0; r < csv.rows.size(); ++r) {
    if (csv.at(r, "t") < from + 1e-9) continue;
    ASSERT_EQ(csv.at(r, "holding"), 1.0) << "t = " << csv.at(r, "t");
    ASSERT_EQ(csv.at(r, "state"), 2.0) << "t = " << csv.at(r, "t");  // PAUSED
  }
}

// An endpoint with its device external and no device: it exits with the no-peer code (3)
// and names the topic it waited for.
TEST_F(DeviceRun, ADeviceThatNeverAppearsEndsTheEndpointWithTheNoPeerCode) {
  const std::vector<std::string> sets{"device.follower=external"};
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, 3.0, sets, {"--match-timeout", "3"});
  Process l = start("teleop-leader", out, 3.0, sets, {"--match-timeout", "3"});
  Process f = start("teleop-follower", out, 3.0, sets, {"--match-timeout", "3"});
  EXPECT_EQ(f.wait(30.0), 3) << f.log();
  EXPECT_NE(f.log().find("measured_js"), std::string::npos) << f.log();
  l.signal(SIGINT);
  c.signal(SIGINT);
  l.wait(30.0);
  c.wait(30.0);
}

// Forged commands from device_injector: each class rejected under its reason, counted, and
// none applied (the marker 3.33 N·m never in the device's log, no NaN).
TEST_F(DeviceRun, ForgedCommandsAreRejectedByReasonAndNeverApplied) {
  start_at = realtime_now_ns() + 1'500'000'000;
  Process d = device("follower", 3.0, {});
  Process inj({std::string(TELEOP_TEST_BIN_DIR) + "/device_injector", "--domain",
               std::to_string(domain), "--side", "follower", "--duration", "2.5", "--every", "10"},
              out + "/injector.log");
  ASSERT_EQ(inj.wait(30.0), 0) << inj.log();
  EXPECT_EQ(d.wait(30.0), 0) << d.log();
  const json j = read_json(out + "/follower-device.json");
  const json& rej = j["commands"]["rejected"];
  for (const char* reason : {"size", "non_finite", "names", "second_sender"})
    EXPECT_GT(rej[reason].get<double>(), 100.0) << reason << "\n" << rej.dump() << inj.log();
  EXPECT_GT(j["commands"]["accepted"].get<double>(), 1000.0) << j["commands"].dump();
  const Csv csv = read_csv(out + "/follower-device.csv");
  ASSERT_GT(csv.rows.size(), 2000u);
  for (size_t r = 0; r < csv.rows.size(); ++r)
    for (const char* col : {"cmd_1", "cmd_2", "tauf_1", "tauf_2"}) {
      const double v = csv.at(r, col);
      ASSERT_TRUE(std::isfinite(v)) << col << " at t = " << csv.at(r, "t");
      ASSERT_NE(v, 3.33) << col << " at t = " << csv.at(r, "t");
    }
}

}  // namespace
