// The distributed runtime end to end (issue 3, "Tests"): the real teleop-leader,
// teleop-follower and teleop-channel processes over loopback DDS, each test on a domain of
// its own, asserting on what the programs wrote.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "runtime_test_support.hpp"

namespace {

using nlohmann::json;
using namespace teleop::testing;

double one_way_p(const json& side, const char* which, const char* p) {
  return side["measured_delay_s"][which][p].get<double>();
}

TEST_F(RuntimeTest, ConstantDelayIsMeasuredOneWayAndByRoundTrip) {
  const std::vector<std::string> sets{"delay.forward=" + kConst100, "delay.backward=" + kConst100};
  run_three(3.0, sets, out + "/sync");
  const json f = read_json(out + "/sync/follower.json");
  ASSERT_GT(f["measured_delay_s"]["one_way"]["count"].get<double>(), 2000);
  EXPECT_NEAR(one_way_p(f, "one_way", "p99"), 0.1, 0.001);
  EXPECT_NEAR(one_way_p(f, "one_way", "p1"), 0.1, 0.001);
  EXPECT_EQ(f["safe_hold_entries"], 0);

  std::vector<std::string> none = sets;
  none.push_back("runtime.clock_sync=none");
  run_three(3.0, none, out + "/none");
  for (const char* side : {"follower", "leader"}) {
    const json j = read_json(out + "/none/" + side + ".json");
    EXPECT_EQ(j["clock_sync"], "none");
    ASSERT_GT(j["measured_delay_s"]["round_trip_half"]["count"].get<double>(), 2000) << side;
    EXPECT_NEAR(one_way_p(j, "round_trip_half", "p99"), 0.1, 0.002) << side;
    EXPECT_NEAR(one_way_p(j, "round_trip_half", "p1"), 0.1, 0.002) << side;
  }
}

// The distributed run agrees with the batch simulator (issue 3: rms tracking errors within
// 3 %, max |energy error| within 15 %), through `teleop run`; on Cyclone DDS, on Fast DDS, and
// with the two vendors mixed on the wire (issue 12: leader and follower on one, the channel on
// the other, both ways round).
struct EquivalenceCase {
  const char* controller;
  const char* transport;  // teleop run --transport
  const char* name;       // the test's name suffix
};
// What ctest shows for a case: its name, not the struct's bytes.
void PrintTo(const EquivalenceCase& c, std::ostream* os) { *os << c.transport; }
class Equivalence : public RuntimeTest, public ::testing::WithParamInterface<EquivalenceCase> {};

TEST_P(Equivalence, DistributedRunMatchesTeleopSim) {
  const std::string c = GetParam().controller;
  const std::string transport = GetParam().transport;
  if (transport != "cyclonedds" && !kHaveFastDds)
    GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  const auto sim = teleop::testing::run_teleop("sim " + kPaper + " --controller " + c +
                                               " --duration 8 --quiet --out " + out + "/sim");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const auto run = teleop::testing::run_teleop(
      "run " + kPaper + " --controller " + c + " --duration 8 --domain " + std::to_string(domain) +
      " --transport " + transport + " --out " + out + "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("transport leader="), std::string::npos) << run.output;
  const json a = read_json(out + "/sim/summary.json")["controllers"][c];
  const json b = read_json(out + "/run/summary.json")["controllers"][c];
  for (const char* m : {"rms_tracking_error", "rms_delayed_tracking_error"}) {
    const double x = a[m].get<double>(), y = b[m].get<double>();
    EXPECT_NEAR(y, x, 0.03 * x) << m;
  }
  const double e = a["max_abs_energy_error"].get<double>();
  EXPECT_NEAR(b["max_abs_energy_error"].get<double>(), e, 0.15 * e);
  const json rt = read_json(out + "/run/summary.json")["runtime"];
  EXPECT_EQ(rt["leader"]["safe_hold_entries"], 0);
  EXPECT_EQ(rt["follower"]["safe_hold_entries"], 0);
  // Each program ran on the transport it was given, and says so in its summary.
  const std::map<std::string, std::map<std::string, std::string>> expected{
      {"cyclonedds",
       {{"leader", "cyclonedds"}, {"channel", "cyclonedds"}, {"follower", "cyclonedds"}}},
      {"fastdds", {{"leader", "fastdds"}, {"channel", "fastdds"}, {"follower", "fastdds"}}},
      {"leader=fastdds,channel=cyclonedds,follower=fastdds",
       {{"leader", "fastdds"}, {"channel", "cyclonedds"}, {"follower", "fastdds"}}},
      {"leader=cyclonedds,channel=fastdds,follower=cyclonedds",
       {{"leader", "cyclonedds"}, {"channel", "fastdds"}, {"follower", "cyclonedds"}}}};
  for (const auto& [role, t] : expected.at(transport)) EXPECT_EQ(rt["transport"][role], t) << role;
  // Not secured: each program says so (null, not a missing key).
  for (const char* role : {"leader", "channel", "follower"})
    EXPECT_TRUE(rt["security"].contains(role) && rt["security"][role].is_null()) << role << "\n"
                                                                                 << rt.dump();
  // Slow cross-vendor discovery still lets every program start at tick 0.
  for (const char* side : {"leader", "follower"})
    EXPECT_EQ(read_json(out + "/run/" + side + ".json")["first_tick"], 0) << side;
  // TDPA's defining property in the distributed run: neither port's observed energy below 0
  // (issue 27); the other laws have no observer and say nothing.
  double sent = 0.0;  // J, the larger of the two ports' (energy flowed through the channel)
  for (const char* side : {"leader", "follower"}) {
    const json j = read_json(out + "/run/" + side + ".json");
    if (c != "tdpa") {
      EXPECT_FALSE(j.contains("passivity")) << side;
      continue;
    }
    ASSERT_TRUE(j.contains("passivity")) << side;
    EXPECT_GE(j["passivity"]["observed_energy_min_j"].get<double>(), -1e-12) << side;
    sent = std::max(sent, j["passivity"]["energy_sent_j"].get<double>());
  }
  if (c == "tdpa") {
    EXPECT_GT(sent, 1e-4);
  }
  // teleop report works on the output of teleop run.
  const auto rep = teleop::testing::run_teleop("report " + out + "/run");
  EXPECT_EQ(rep.code, 0) << rep.output;
}

INSTANTIATE_TEST_SUITE_P(
    PaperScenario, Equivalence,
    ::testing::Values(EquivalenceCase{"afpd_d", "cyclonedds", "afpd_d"},
                      EquivalenceCase{"pd_d", "cyclonedds", "pd_d"},
                      EquivalenceCase{"wave", "cyclonedds", "wave"},
                      EquivalenceCase{"tdpa", "cyclonedds", "tdpa"},
                      EquivalenceCase{"afpd_d", "fastdds", "afpd_d_FastDds"},
                      EquivalenceCase{"afpd_d",
                                      "leader=fastdds,channel=cyclonedds,follower=fastdds",
                                      "afpd_d_EndpointsFastDdsChannelCyclone"},
                      EquivalenceCase{"afpd_d",
                                      "leader=cyclonedds,channel=fastdds,follower=cyclonedds",
                                      "afpd_d_EndpointsCycloneChannelFastDds"}),
    [](const ::testing::TestParamInfo<EquivalenceCase>& i) { return std::string(i.param.name); });

// The other half of TDPA's property (issue 27): without the passivity controller (the
// observers only) a port hands out more energy than the other side put in, in a distributed
// run as in `teleop sim` (tests/unit/sim/test_baselines.cpp). With it: Equivalence/tdpa.
TEST_F(RuntimeTest, TdpaWithoutItsPassivityControllerLetsAPortObserveNegativeEnergy) {
  const auto run = teleop::testing::run_teleop(
      "run " + kPaper + " --controller tdpa --duration 8 --domain " + std::to_string(domain) +
      " --set controller.tdpa.passivity_controller=off --out " + out + "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  double lowest = 0.0;
  for (const char* side : {"leader", "follower"})
    lowest = std::min(
        lowest, read_json(out + "/run/" + side + ".json")["passivity"]["observed_energy_min_j"]
                    .get<double>());
  EXPECT_LT(lowest, -1e-3);
}

// The Franka cutting experiment (issue 14; docs/control.md) distributed: the Panda from URDF
// through KDL in the three programs at 1 kHz, through `teleop run`, against `teleop sim` on
// the same scenario. 12 s: the approach, the press (from about 4 s) and the first ~60 mm of
// the line (the cut starts at about 8.4 s). The tracking errors within the 3 % of the paper
// scenario's test, the cut metrics in the run's summary (computed from the follower's log by the
// batch simulator's code) and their tool path for `teleop report`.
TEST_F(RuntimeTest, PandaCuttingRunMatchesTeleopSim) {
  const std::string cfg = kSource + "/config/experiment_panda.json";
  const std::string c = "pd_d";
  const auto sim = teleop::testing::run_teleop("sim " + cfg + " --controller " + c +
                                               " --duration 12 --quiet --out " + out + "/sim");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const auto run =
      teleop::testing::run_teleop("run " + cfg + " --controller " + c + " --duration 12 --domain " +
                                  std::to_string(domain) + " --out " + out + "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  EXPECT_NE(run.output.find("cut_%"), std::string::npos) << "no cut table:\n" << run.output;
  const json a = read_json(out + "/sim/summary.json")["controllers"][c];
  const json b = read_json(out + "/run/summary.json")["controllers"][c];
  for (const char* m : {"rms_tracking_error", "rms_delayed_tracking_error"}) {
    const double x = a[m].get<double>(), y = b[m].get<double>();
    EXPECT_NEAR(y, x, 0.03 * x) << m;
  }
  ASSERT_TRUE(a.contains("cut")) << a.dump(1);
  ASSERT_TRUE(b.contains("cut")) << b.dump(1);
  for (const char* k : {"length", "fraction_cut", "contact_losses", "longest_gap", "ticks_cutting",
                        "force_mean", "force_std", "deviation_rms", "deviation_max"})
    ASSERT_TRUE(b["cut"].contains(k) && b["cut"][k].is_number()) << k << ": " << b["cut"].dump(1);
  // The tool cut in both, the same stretch of the line and with the same force (3 %).
  const json& ca = a["cut"];
  const json& cb = b["cut"];
  EXPECT_GT(ca["fraction_cut"].get<double>(), 0.1) << ca.dump(1);
  for (const char* k : {"fraction_cut", "force_mean", "ticks_cutting"}) {
    const double x = ca[k].get<double>(), y = cb[k].get<double>();
    EXPECT_NEAR(y, x, 0.03 * x) << k;
  }
  const json rt = read_json(out + "/run/summary.json")["runtime"];
  EXPECT_EQ(rt["leader"]["safe_hold_entries"], 0);
  EXPECT_EQ(rt["follower"]["safe_hold_entries"], 0);
  // The tool path as teleop sim writes it, one row per tick, and teleop report draws Fig. 8.
  const Csv path = read_csv(out + "/run/cut_" + c + ".csv");
  EXPECT_EQ(path.rows.size(), 12001u);
  const auto rep = teleop::testing::run_teleop("report " + out + "/run");
  EXPECT_EQ(rep.code, 0) << rep.output;
  EXPECT_TRUE(std::filesystem::is_regular_file(out + "/run/fig8_cut.png")) << rep.output;
}

// Discovery across vendors takes about 1 s (Cyclone with Cyclone: milliseconds). The programs
// started directly with the fixture's 1.5 s margin, in an asymmetric mix (leader on Fast DDS,
// channel and follower on Cyclone), still all start at tick 0, hear each other from the start
// and never hold: slow discovery does not fail the run (issue 12).
TEST_F(RuntimeTest, MixedVendorsStartOnTimeWithinTheStartMargin) {
  if (!kHaveFastDds) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  const std::vector<std::string> sets{"delay.forward=" + kConst100, "delay.backward=" + kConst100};
  const Transports tr{"fastdds", "cyclonedds", "cyclonedds"};
  run_three(3.0, sets, out, tr);
  for (const char* side : {"leader", "follower"}) {
    SCOPED_TRACE(side);
    const json j = read_json(out + "/" + side + ".json");
    EXPECT_EQ(j["transport"], std::string(side) == "leader" ? "fastdds" : "cyclonedds");
    EXPECT_EQ(j["first_tick"], 0);
    EXPECT_EQ(j["safe_hold_entries"], 0);
    EXPECT_EQ(j["peer_heard"], true);
    EXPECT_EQ(j["fault"], "none");
    ASSERT_GT(j["measured_delay_s"]["one_way"]["count"].get<double>(), 2000);
    EXPECT_NEAR(one_way_p(j, "one_way", "p99"), 0.1, 0.002);
  }
  const json c = read_json(out + "/channel.json");
  EXPECT_EQ(c["transport"], "cyclonedds");
  EXPECT_EQ(c["rejected_over_bound"], 0);
  // The log of each program says which transport and which file it used.
  const std::string log = teleop::testing::read_file(out + "/teleop-leader.log");
  EXPECT_NE(log.find("transport fastdds, configuration"), std::string::npos) << log;
}

// The behaviour tests below, once with the three programs on Cyclone DDS and once on Fast DDS
// (issue 12: several pairs, loss models and safe-hold work on either vendor).
class OnEachVendor : public RuntimeTest, public ::testing::WithParamInterface<const char*> {
 protected:
  void SetUp() override {
    if (vendor() != "cyclonedds" && !kHaveFastDds)
      GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  }
  std::string vendor() const { return GetParam(); }
  Transports all() const { return {vendor(), vendor(), vendor()}; }
  // --transport for start(), plus any other arguments.
  std::vector<std::string> on_vendor(std::vector<std::string> extra = {}) const {
    extra.insert(extra.begin(), {"--transport", vendor()});
    return extra;
  }
};

// Channel killed at 2 s: safe-hold within watchdog_timeout + 50 ms, the follower comes to
// rest; channel restarted: both re-engage, and torques change no faster than the ramp.
TEST_P(OnEachVendor, ChannelLossSafeHoldAndRampedRearm) {
  const std::vector<std::string> sets{"delay.forward=" + kConst100, "delay.backward=" + kConst100};
  const double duration = 8.0;
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out + "/c1", duration, sets, on_vendor());
  Process l = start("teleop-leader", out, duration, sets, on_vendor());
  Process f = start("teleop-follower", out, duration, sets, on_vendor());
  auto sleep_until_run_time = [&](double t) {
    const std::int64_t target = start_at + static_cast<std::int64_t>(t * 1e9);
    const std::int64_t now = realtime_now_ns();
    if (target > now) std::this_thread::sleep_for(std::chrono::nanoseconds(target - now));
  };
  sleep_until_run_time(2.0);
  c.signal(SIGKILL);
  const double t_kill = static_cast<double>(realtime_now_ns() - start_at) * 1e-9;
  c.wait(5.0);
  sleep_until_run_time(4.0);
  Process c2 = start("teleop-channel", out + "/c2", duration, sets, on_vendor());
  EXPECT_EQ(l.wait(duration + 20), 0) << l.log();
  EXPECT_EQ(f.wait(duration + 20), 0) << f.log();
  EXPECT_EQ(c2.wait(duration + 20), 0) << c2.log();

  for (const char* side : {"leader", "follower"}) {
    SCOPED_TRACE(side);
    const Csv log = read_csv(out + "/" + side + ".csv");
    ASSERT_GT(log.rows.size(), 7000u);
    const std::string tau = std::string(side) == "leader" ? "taul_" : "tauf_";
    size_t enter = 0, rearm_start = 0, rearm_end = 0;
    for (size_t k = 1; k < log.rows.size(); ++k) {
      const double m = log.at(k, "mode"), m0 = log.at(k - 1, "mode");
      if (m == 2 && m0 != 2 && enter == 0) enter = k;
      if (m0 == 2 && m == 1 && rearm_start == 0) rearm_start = k;
      if (rearm_start && !rearm_end && log.at(k, "coupling") >= 1.0) rearm_end = k;
    }
    ASSERT_GT(enter, 0u) << "never entered safe-hold";
    const double t_enter = log.at(enter, "t");
    EXPECT_GT(t_enter, t_kill);
    EXPECT_LE(t_enter, t_kill + 0.2 + 0.05);
    ASSERT_GT(rearm_start, enter) << "never re-engaged";
    ASSERT_GT(rearm_end, rearm_start) << "coupling never back to 1";
    // The ramp: coupling rises over rearm_ramp = 1 s.
    EXPECT_NEAR(log.at(rearm_end, "t") - log.at(rearm_start, "t"), 1.0, 0.01);
    // Torque steps during the re-arm stay within the steady engaged operation's (0.5–2 s)
    // steps plus the ramp's own share; without the ramp the step would be the full
    // difference between the safe-hold and the coupled torque.
    auto max_step = [&](size_t a, size_t b) {
      double m = 0.0;
      for (size_t k = a + 1; k <= b; ++k)
        for (int i = 1; i <= 2; ++i)
          m = std::max(m, std::fabs(log.at(k, tau + std::to_string(i)) -
                                    log.at(k - 1, tau + std::to_string(i))));
      return m;
    };
    const double steady = max_step(500, 2000);
    const double rearm = max_step(rearm_start - 1, rearm_end);
    EXPECT_LE(rearm, 2.0 * steady + 0.05) << "steady " << steady;
    if (std::string(side) == "follower") {
      // At rest before the channel returns (it was held for about 2 s).
      const size_t before = rearm_start - 600;  // rearm_time 0.5 s: samples flow again
      for (int i = 1; i <= 2; ++i)
        EXPECT_LT(std::fabs(log.at(before, "dqf_" + std::to_string(i))), 0.01);
    }
    const json j = read_json(out + "/" + side + ".json");
    EXPECT_EQ(j["safe_hold_entries"], 1);
    EXPECT_EQ(j["mode_at_end"], "engaged");
  }
}

// The receive-side checks, once with every program on Cyclone and once on Fast DDS (issue 12:
// the protocol checks work on either vendor); the injector is a Cyclone participant, so in
// the second case every forged sample also crosses vendors.
class InjectedBadSamples : public RuntimeTest {
 protected:
  void run_case(const Transports& tr);
};

TEST_F(InjectedBadSamples, AreRejectedAndCounted) { run_case({}); }

TEST_F(InjectedBadSamples, AreRejectedAndCountedOnFastDds) {
  if (!kHaveFastDds) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  run_case({"fastdds", "fastdds", "fastdds"});
}

void InjectedBadSamples::run_case(const Transports& tr) {
  const std::vector<std::string> sets{"delay.forward=" + kConst100, "delay.backward=" + kConst100};
  const double duration = 4.0;
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, duration, sets, {"--transport", tr.channel});
  Process l = start("teleop-leader", out, duration, sets, {"--transport", tr.leader});
  Process f = start("teleop-follower", out, duration, sets, {"--transport", tr.follower});
  const int count = 50;
  const auto inj = teleop::testing::run_command(
      teleop::testing::shell_quote(std::string(TELEOP_TEST_BIN_DIR) + "/sample_injector") +
      " --domain " + std::to_string(domain) + " --kind malformed --dof 2 --count " +
      std::to_string(count) + " --delay-start 1.5");
  EXPECT_EQ(inj.code, 0) << inj.output;
  EXPECT_EQ(l.wait(duration + 20), 0) << l.log();
  EXPECT_EQ(f.wait(duration + 20), 0) << f.log();
  EXPECT_EQ(c.wait(duration + 20), 0) << c.log();
  for (const char* side : {"leader", "follower"}) {
    SCOPED_TRACE(side);
    const json j = read_json(out + "/" + std::string(side) + ".json");
    const json& r = j["rejected"];
    // Best effort over loopback: essentially nothing is lost, but allow a few.
    // A wrong pair id is dropped by the transport's key filter before the protocol sees it
    // (issue 22, docs/transport.md "Floods"): counted as foreign_key, never as pair.
    for (const char* reason :
         {"non_finite", "dof", "foreign_key", "joint_limits", "role", "session"}) {
      EXPECT_GE(r[reason].get<int>(), count - 3) << reason;
      EXPECT_LE(r[reason].get<int>(), count) << reason;
    }
    EXPECT_EQ(r["pair"], 0);
    EXPECT_EQ(j["safe_hold_entries"], 0);
    EXPECT_EQ(j["transport"], std::string(side) == "leader" ? tr.leader : tr.follower);
    // No injected value (3.33 rad, 10 rad) ever reached the controller.
    const Csv log = read_csv(out + "/" + side + ".csv");
    const std::string rx = std::string(side) == "leader" ? "qf_rx_" : "ql_rx_";
    for (size_t k = 0; k < log.rows.size(); ++k)
      for (int i = 1; i <= 2; ++i) {
        const double v = log.at(k, rx + std::to_string(i));
        ASSERT_TRUE(std::isfinite(v));
        ASSERT_GT(std::fabs(v - 3.33), 1e-9) << "row " << k;
        ASSERT_LT(std::fabs(v), 5.0) << "row " << k;
      }
  }
  // The metrics are those of a clean run: compare the follower's delayed tracking with the
  // batch simulator's rows over the same 4 s.
  const Csv fl = read_csv(out + "/follower.csv");
  const auto sim = teleop::testing::run_teleop(
      "sim " + kPaper + " --controller afpd_d --duration 4 --quiet --out " + out +
      "/sim --set 'delay.forward=" + kConst100 + "' --set 'delay.backward=" + kConst100 + "'");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const Csv ref = read_csv(out + "/sim/afpd_d.csv");
  ASSERT_EQ(fl.rows.size(), ref.rows.size());
  double worst = 0.0;
  for (size_t k = 0; k < fl.rows.size(); ++k)
    worst = std::max(worst, std::fabs(fl.at(k, "qf_1") - ref.at(k, "qf_1")));
  EXPECT_LT(worst, 0.02) << "the follower's trajectory departs from the batch run's";
}

TEST_F(RuntimeTest, SigtermKeepsEveryLogRowAndWritesTheSummary) {
  const std::vector<std::string> sets{"delay.forward=" + kConst100, "delay.backward=" + kConst100};
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, 30.0, sets);
  Process l = start("teleop-leader", out, 30.0, sets);
  Process f = start("teleop-follower", out, 30.0, sets);
  const std::int64_t stop_at = start_at + 2'500'000'000;
  std::this_thread::sleep_for(std::chrono::nanoseconds(stop_at - realtime_now_ns()));
  for (Process* p : {&l, &f, &c}) p->signal(SIGTERM);
  EXPECT_EQ(l.wait(10), 0) << l.log();
  EXPECT_EQ(f.wait(10), 0) << f.log();
  EXPECT_EQ(c.wait(10), 0) << c.log();
  for (const char* side : {"leader", "follower"}) {
    SCOPED_TRACE(side);
    const json j = read_json(out + "/" + std::string(side) + ".json");
    EXPECT_TRUE(j["interrupted"].get<bool>());
    const Csv log = read_csv(out + "/" + side + ".csv");
    ASSERT_EQ(static_cast<long>(log.rows.size()), j["ticks"].get<long>());
    // Rows 0..K consecutive, the last one at the stop (2.5 s, give or take the signal).
    for (size_t k = 0; k < log.rows.size(); ++k)
      ASSERT_NEAR(log.at(k, "t"), 0.001 * static_cast<double>(k), 1e-9) << "row " << k;
    EXPECT_NEAR(log.at(log.rows.size() - 1, "t"), 2.5, 0.3);
  }
  EXPECT_TRUE(std::filesystem::exists(out + "/channel.json"));
}

TEST_P(OnEachVendor, TwoPairsThroughOneChannelEachWithItsOwnDelay) {
  const std::string c60 = R"({"type":"constant","value":0.06})";
  const std::string c150 = R"({"type":"constant","value":0.15})";
  const double duration = 3.0;
  start_at = realtime_now_ns() + 1'500'000'000;
  const std::vector<std::string> none;
  Process ch =
      start("teleop-channel", out, duration, none,
            on_vendor({"--pair", "0", "--pair", "1", "--pair-set", "0:delay.forward=" + c60,
                       "--pair-set", "0:delay.backward=" + c60, "--pair-set",
                       "1:delay.forward=" + c150, "--pair-set", "1:delay.backward=" + c150}));
  std::vector<Process> ps;
  for (int p = 0; p < 2; ++p)
    for (const char* prog : {"teleop-leader", "teleop-follower"})
      ps.push_back(start(prog, out + "/pair" + std::to_string(p), duration, none,
                         on_vendor({"--pair", std::to_string(p)})));
  for (Process& p : ps) EXPECT_EQ(p.wait(duration + 20), 0) << p.log();
  EXPECT_EQ(ch.wait(duration + 20), 0) << ch.log();
  const double expect[2] = {0.06, 0.15};
  for (int p = 0; p < 2; ++p)
    for (const char* side : {"leader", "follower"}) {
      SCOPED_TRACE(std::to_string(p) + side);
      const json j = read_json(out + "/pair" + std::to_string(p) + "/" + side + ".json");
      EXPECT_NEAR(one_way_p(j, "one_way", "p50"), expect[p], 0.001);
      EXPECT_EQ(j["safe_hold_entries"], 0);
      // One DDS partition per pair: the other pair's samples never reach this endpoint.
      EXPECT_EQ(j["rejected"]["pair"].get<int>(), 0);
      EXPECT_EQ(j["rejected"]["total"], 0);
      EXPECT_GT(j["samples_received"].get<int>(), 2500);
    }
}

TEST_P(OnEachVendor, LossyChannelStaysFiniteAndEngaged) {
  const std::string bern =
      R"({"type":"constant","value":0.05,"loss":{"model":"bernoulli","p":0.2},"seed":3})";
  const std::string ge =
      R"({"type":"constant","value":0.05,"loss":{"model":"gilbert_elliott","p_good_to_bad":0.02,"p_bad_to_good":0.2,"loss_good":0.0,"loss_bad":1.0},"duplicate":0.05,"seed":4})";
  for (const auto& [name, profile] : {std::pair{"bernoulli", bern}, std::pair{"ge", ge}}) {
    SCOPED_TRACE(name);
    const std::string dir = out + "/" + name;
    run_three(3.0, {"delay.forward=" + profile, "delay.backward=" + profile}, dir, all());
    for (const char* side : {"leader", "follower"}) {
      const json j = read_json(dir + "/" + side + ".json");
      EXPECT_EQ(j["safe_hold_entries"], 0) << side;
      EXPECT_EQ(j["mode_at_end"], "engaged") << side;
      const Csv log = read_csv(dir + "/" + side + ".csv");
      ASSERT_GT(log.rows.size(), 2900u);
      for (const auto& row : log.rows)
        for (double v : row) ASSERT_TRUE(std::isfinite(v)) << side;
    }
    const json ch = read_json(dir + "/channel.json");
    for (const char* d : {"forward", "backward"}) {
      const double rx = ch[d]["received"].get<double>(), dropped = ch[d]["dropped"].get<double>();
      ASSERT_GT(rx, 2500) << d;
      // Bernoulli 0.2; Gilbert–Elliott stationary loss 0.02 / 0.22 ≈ 0.09.
      const double expect = std::string(name) == "bernoulli" ? 0.2 : 0.02 / 0.22;
      EXPECT_NEAR(dropped / rx, expect, 0.05) << d;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Vendors, OnEachVendor, kVendors, vendor_name);

TEST_F(RuntimeTest, BadCommandLinesExit2AndMissingPeersExit3) {
  using teleop::testing::run_command;
  using teleop::testing::shell_quote;
  for (const char* prog : {"teleop-leader", "teleop-follower", "teleop-channel"}) {
    SCOPED_TRACE(prog);
    const std::string p = shell_quote(kBin + "/" + prog);
    const std::string cfg = " --config " + shell_quote(kPaper);
    const std::string base = cfg + " --domain " + std::to_string(domain) + " --out " + out;
    auto r = run_command(p + " --help");
    EXPECT_EQ(r.code, 0);
    EXPECT_NE(r.output.find("--domain"), std::string::npos);
    r = run_command(p + cfg + " --out " + out);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--domain"), std::string::npos) << r.output;
    r = run_command(p + base + " --set controller.kb=-1");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("controller.kb"), std::string::npos) << r.output;
    r = run_command(p + base + " --set runtime.watchdog_timeout=0");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("runtime.watchdog_timeout"), std::string::npos) << r.output;
    r = run_command(p + base + " --set runtime.nonsense=1");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("unknown key"), std::string::npos) << r.output;
    r = run_command(p + " --config /nonexistent.json --domain 1 --out " + out);
    EXPECT_EQ(r.code, 2);
    r = run_command(p + base + " --cpus 0-x");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--cpus 0-x: expected a CPU list"), std::string::npos) << r.output;
    r = run_command(p + base + " --cpus 1000");  // no machine here has CPU 1000
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("none of these CPUs is online"), std::string::npos) << r.output;
    r = run_command("env -u CYCLONEDDS_URI " + p + base);
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("CYCLONEDDS_URI"), std::string::npos) << r.output;
    // --transport (docs/transport.md): a bad name, and Fast DDS's own default profiles refused.
    r = run_command(p + base + " --transport opensplice");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.output.find("--transport"), std::string::npos) << r.output;
    if (kHaveFastDds) {
      r = run_command("env -u TELEOP_FASTDDS_PROFILES " + p + base + " --transport fastdds");
      EXPECT_EQ(r.code, 2);
      EXPECT_NE(r.output.find("TELEOP_FASTDDS_PROFILES is not set"), std::string::npos) << r.output;
      r = run_command("env FASTRTPS_DEFAULT_PROFILES_FILE=/etc/hostname " + p + base +
                      " --transport fastdds");
      EXPECT_EQ(r.code, 2);
      EXPECT_NE(r.output.find("FASTRTPS_DEFAULT_PROFILES_FILE is set"), std::string::npos)
          << r.output;
      const std::string cwd = out + "/with-default-profile";
      std::filesystem::create_directories(cwd);
      std::ofstream(cwd + "/DEFAULT_FASTRTPS_PROFILES.xml") << "<dds/>\n";
      r = run_command("cd " + shell_quote(cwd) + " && " + p + base + " --transport fastdds");
      EXPECT_EQ(r.code, 2);
      EXPECT_NE(r.output.find("DEFAULT_FASTRTPS_PROFILES.xml in the working directory"),
                std::string::npos)
          << r.output;
      // DDS Security on Fast DDS too: the credentials are checked first, as on Cyclone.
      r = run_command(p + base + " --transport fastdds --security " + shell_quote(out));
      EXPECT_EQ(r.code, 3) << r.output;
      EXPECT_NE(r.output.find("DDS Security: " + out + "/"), std::string::npos) << r.output;
      EXPECT_NE(r.output.find("missing"), std::string::npos) << r.output;
      // A Fast DDS program alone on its domain: exit 3 like a Cyclone one.
      r = run_command(p + base + " --transport fastdds --match-timeout 1");
      EXPECT_EQ(r.code, 3) << r.output;
      EXPECT_NE(r.output.find("no DDS peer"), std::string::npos) << r.output;
      EXPECT_NE(r.output.find("transport fastdds, configuration"), std::string::npos) << r.output;
    }
    // Nobody else on this domain: exit 3 after the timeout, with the reason.
    r = run_command(p + base + " --match-timeout 1");
    EXPECT_EQ(r.code, 3) << r.output;
    EXPECT_NE(r.output.find("no DDS peer"), std::string::npos) << r.output;
  }
  // teleop run --transport: a single name or role=name,...; anything else exits 2 naming it.
  for (const char* bad :
       {"nope", "leader=nope", "pilot=fastdds", "leader=fastdds,leader=fastdds", "leader"}) {
    SCOPED_TRACE(bad);
    const auto r = teleop::testing::run_teleop("run " + kPaper + " --duration 1 --domain " +
                                               std::to_string(domain) + " --out " + out +
                                               "/bad-transport --transport " + bad);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--transport"), std::string::npos) << r.output;
  }
}

}  // namespace
