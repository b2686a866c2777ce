// The fault suite (issue 10): the real teleop-leader, teleop-follower and teleop-channel over
// loopback DDS, one fault per case, each asserting what the programs observably did —
// rejections by reason, lost counts, safe-hold entries by reason, the largest torque step per
// tick, the exit codes — never just that nothing crashed. The forged samples come from
// tests/support/sample_injector.cpp, which learns the real session, seq and position from the
// traffic first, so every forgery is as plausible as it can be.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "runtime_test_support.hpp"
#include "teleop/util/exit_codes.hpp"

namespace {

using nlohmann::json;
using namespace teleop::testing;

const std::string kConst50 = R"({"type":"constant","value":0.05})";
const std::vector<std::string> kSets{"delay.forward=" + kConst50, "delay.backward=" + kConst50};

class FaultSuite : public RuntimeTest {
 protected:
  // Runs the injector against this test's domain; returns its exit code.
  int inject(const std::string& kind, int count, double delay_start,
             const std::string& extra = "") {
    const auto r = run_command(shell_quote(std::string(TELEOP_TEST_BIN_DIR) + "/sample_injector") +
                               " --domain " + std::to_string(domain) + " --kind " + kind +
                               " --count " + std::to_string(count) + " --delay-start " +
                               std::to_string(delay_start) + " " + extra);
    EXPECT_EQ(r.code, 0) << kind << ": " << r.output;
    return r.code;
  }
  void sleep_until_run_time(double t) const {
    const std::int64_t target = start_at + static_cast<std::int64_t>(t * 1e9);
    const std::int64_t now = realtime_now_ns();
    if (target > now) std::this_thread::sleep_for(std::chrono::nanoseconds(target - now));
  }
  struct Three {
    Process channel, leader, follower;
  };
  // The three programs for `duration` s; `during` runs while they do; then all must exit
  // with the given codes.
  void run_with(double duration, const std::function<void(Three&)>& during, int leader_rc = 0,
                int follower_rc = 0) {
    start_at = realtime_now_ns() + 1'500'000'000;
    Three p{start("teleop-channel", out, duration, kSets), start("teleop-leader", out, duration, kSets),
            start("teleop-follower", out, duration, kSets)};
    during(p);
    Process& c = p.channel;
    Process& l = p.leader;
    Process& f = p.follower;
    EXPECT_EQ(l.wait(duration + 20), leader_rc) << l.log();
    EXPECT_EQ(f.wait(duration + 20), follower_rc) << f.log();
    EXPECT_EQ(c.wait(duration + 20), 0) << c.log();
  }
  // The yardstick of a clean run: the largest torque step per tick of the batch simulator
  // on the same scenario and duration (contact with the wall makes steps of its own).
  double batch_torque_step(double duration, const std::string& prefix = "tauf_") {
    const auto r = run_teleop("sim " + shell_quote(kPaper) + " --controller afpd_d --duration " +
                              std::to_string(duration) + " --quiet --out " + shell_quote(out + "/sim") +
                              " --set " + shell_quote(kSets[0]) + " --set " + shell_quote(kSets[1]));
    EXPECT_EQ(r.code, 0) << r.output;
    return max_step(read_csv(out + "/sim/afpd_d.csv"), prefix, 2);
  }
};

// Found: one sample with seq near INT64_MAX locked the follower out for the rest of the run.
TEST_F(FaultSuite, ASeqNearInt64MaxIsRejectedAndLocksNothingOut) {
  run_with(4.0, [&](Three&) { inject("seq_max", 50, 0.5); });
  const json f = read_json(out + "/follower.json");
  EXPECT_GE(f["rejected"]["seq_window"].get<int>(), 47);
  EXPECT_EQ(f["safe_hold_entries"], 0);
  EXPECT_EQ(f["mode_at_end"], "engaged");
  EXPECT_EQ(f["sessions"], 1);
  EXPECT_LT(f["lost"].get<int>(), 20) << "the real stream kept being accepted";
}

// A sample of another wire layout's version (a program built from another tree, docs/
// transport.md "Wire version") is refused by its reason, and the real stream goes on.
TEST_F(FaultSuite, ASampleOfAnotherWireVersionIsRefusedByItsReason) {
  run_with(4.0, [&](Three&) { inject("wire_version", 50, 0.5); });
  const json f = read_json(out + "/follower.json");
  EXPECT_GE(f["rejected"]["wire_version"].get<int>(), 47) << f.dump();
  EXPECT_EQ(f["safe_hold_entries"], 0);
  EXPECT_EQ(f["mode_at_end"], "engaged");
  EXPECT_EQ(f["sessions"], 1);
  EXPECT_LT(f["lost"].get<int>(), 20) << "the real stream kept being accepted";
}

// Found: a t_send an hour in the future or past was accepted (its delay logged as −3600 s).
TEST_F(FaultSuite, ATSendAnHourOffIsRejected) {
  run_with(4.0, [&](Three&) {
    inject("t_future", 30, 0.3);
    inject("t_past", 30, 0.0);
  });
  const json f = read_json(out + "/follower.json");
  // Each forgery carries the next seq: refused for its time, or as old when the real sample
  // of that seq came first.
  const int time = f["rejected"]["time_window"].get<int>();
  EXPECT_GE(time, 30);
  EXPECT_GE(time + f["rejected"]["old_seq"].get<int>(), 57);
  EXPECT_EQ(f["safe_hold_entries"], 0);
  // Every measured one-way delay is the channel's 50 ms, none is −3600 s.
  EXPECT_NEAR(f["measured_delay_s"]["one_way"]["p1"].get<double>(), 0.05, 0.002);
  EXPECT_NEAR(f["measured_delay_s"]["one_way"]["max"].get<double>(), 0.05, 0.01);
}

// Found: one sample with t_send far in the future (or INT64_MIN) at the channel's input held
// every later sample of that stream behind it: queue full, the follower held to the end.
TEST_F(FaultSuite, AFarReleaseTimeAtTheChannelIsDroppedNotQueued) {
  run_with(4.0, [&](Three&) {
    inject("channel_future", 20, 0.3);
    inject("channel_min", 20, 0.0);
  });
  const json ch = read_json(out + "/channel.json");
  EXPECT_GE(ch["forward"]["out_of_bounds"].get<int>(), 37);
  EXPECT_EQ(ch["forward"]["overflow"], 0);
  const json f = read_json(out + "/follower.json");
  EXPECT_EQ(f["safe_hold_entries"], 0);
  EXPECT_EQ(f["mode_at_end"], "engaged");
}

// Found: a plausible forged sample (the next seq, q 2 rad off) moved the follower 1.4 rad
// with an 18.8 N·m torque step.
TEST_F(FaultSuite, AForgedPositionStepNeverReachesTheController) {
  run_with(4.0, [&](Three&) { inject("position_step", 50, 0.5); });
  const json f = read_json(out + "/follower.json");
  const int step = f["rejected"]["position_step"].get<int>();
  const int old = f["rejected"]["old_seq"].get<int>();
  EXPECT_GT(step, 0);
  EXPECT_GE(step + old, 47) << "each forgery is refused, whichever arrives first";
  EXPECT_EQ(f["safe_hold_entries"], 0);
  const Csv fl = read_csv(out + "/follower.csv");
  // The leader's state as received never jumps more than the velocity limit allows
  // (100 rad/s over 1 ms), and the torque stays as smooth as in a clean run.
  EXPECT_LT(max_step(fl, "ql_rx_", 2), 0.1);
  EXPECT_LT(max_step(fl, "tauf_", 2), 1.5 * batch_torque_step(4.0) + 0.05);
}

// Issue 22: one forged sample with the session id and a seq 200 ahead (the step allowance
// grew with the seq gap: 20 rad) moved the received q by 1.54 rad in one tick; 27 of them in
// 4 s took the follower 2.1 rad off while it stayed engaged.
TEST_F(FaultSuite, AForgedSeqGapBuysNoLargerPositionStep) {
  run_with(5.0, [&](Three&) { inject("position_jump", 27, 0.5, "--interval 150"); });
  const json f = read_json(out + "/follower.json");
  // Refused for its step; one built on a real sample the follower had long passed (the
  // injector starved by the machine's load) is old instead.
  const int step = f["rejected"]["position_step"].get<int>();
  EXPECT_GT(step, 0) << f["rejected"].dump();
  EXPECT_GE(step + f["rejected"]["old_seq"].get<int>(), 25) << f["rejected"].dump();
  EXPECT_EQ(f["safe_hold_entries"], 0) << "the real stream was never shut out";
  EXPECT_EQ(f["mode_at_end"], "engaged");
  const Csv fl = read_csv(out + "/follower.csv");
  EXPECT_LT(max_step(fl, "ql_rx_", 2), 0.1);
  EXPECT_LT(max_step(fl, "tauf_", 2), 1.5 * batch_torque_step(5.0) + 0.05);
}

// Issue 22: one follower sample with a finite contact force of 1e5 N drove the leader to
// 28 kN·m and 574 rad/s, and the leader reported nothing unusual.
TEST_F(FaultSuite, AForceBeyondTheLimitNeverReachesTheLeader) {
  run_with(4.0, [&](Three&) { inject("force_spike", 3, 0.5, "--force 1e5"); });
  const json l = read_json(out + "/leader.json");
  EXPECT_EQ(l["rejected"].value("force_limit", -1), 3) << "counted, whatever its seq";
  EXPECT_EQ(l["safe_hold_entries"], 0);
  EXPECT_EQ(l["mode_at_end"], "engaged");
  const Csv ll = read_csv(out + "/leader.csv");
  double fe = 0.0, dq = 0.0;
  for (size_t k = 0; k < ll.rows.size(); ++k) {
    fe = std::max(fe, std::fabs(ll.at(k, "fe_rx")));
    for (int i = 1; i <= 2; ++i) dq = std::max(dq, std::fabs(ll.at(k, "dql_" + std::to_string(i))));
  }
  EXPECT_LT(fe, 5.0) << "the paper scenario's contact force stays below 1 N";
  EXPECT_LT(dq, 1.0) << "the operator's hand moves at its own pace (0.16 rad/s at most)";
  EXPECT_LT(max_step(ll, "taul_", 2), 1.5 * batch_torque_step(4.0, "taul_") + 0.05);
}

// Issue 22: one sample of a random session with seq = tick and t_send = now (nothing
// sniffed) was taken for a second live leader: safe-hold for 0.9 s, duplicate_peer, exit 1.
TEST_F(FaultSuite, OneStrangerSampleStopsNothing) {
  run_with(4.0, [&](Three&) {
    inject("one_stranger", 1, 1.0, "--start-at " + std::to_string(start_at));
  });
  const json f = read_json(out + "/follower.json");
  EXPECT_EQ(f["rejected"]["other_session"], 1) << "the sample arrived, and was refused";
  EXPECT_EQ(f["duplicate_peer_episodes"], 0);
  EXPECT_EQ(f["safe_hold_entries"], 0);
  EXPECT_EQ(f["fault"], "none");
  EXPECT_EQ(f["mode_at_end"], "engaged");
}

TEST_F(FaultSuite, AReplayedOldSeqIsRejected) {
  run_with(3.0, [&](Three&) { inject("old_seq", 40, 0.3); });
  const json f = read_json(out + "/follower.json");
  EXPECT_GE(f["rejected"]["old_seq"].get<int>(), 37);
  EXPECT_EQ(f["safe_hold_entries"], 0);
}

// Found: a second leader on the same pair was not detected; the follower alternated between
// the two (thousands of switches, 7.7 N·m torque steps per tick) and all exited 0.
TEST_F(FaultSuite, ASecondLeaderIsADuplicatePeerHeldAndReported) {
  run_with(6.0, [&](Three&) { inject("second_leader", 1000, 1.0); }, 0, teleop::kExitFailure);
  const json f = read_json(out + "/follower.json");
  EXPECT_GE(f["duplicate_peer_episodes"].get<int>(), 1);
  EXPECT_EQ(f["safe_hold"]["duplicate_peer"].get<int>(), 1);
  EXPECT_EQ(f["fault"], "duplicate_peer");
  EXPECT_GT(f["rejected"]["other_session"].get<int>(), 900);
  EXPECT_EQ(f["sessions"], 1) << "the lock stayed on the real leader";
  EXPECT_EQ(f["mode_at_end"], "engaged") << "re-armed once the intruder had gone";
  const Csv fl = read_csv(out + "/follower.csv");
  EXPECT_LT(max_step(fl, "ql_rx_", 2), 0.1) << "never switched to the intruder's positions";
  // One unramped step into safe-hold at most, never a train of them.
  int big = 0;
  for (size_t k = 1; k < fl.rows.size(); ++k)
    for (int i = 1; i <= 2; ++i)
      if (std::fabs(fl.at(k, "tauf_" + std::to_string(i)) -
                    fl.at(k - 1, "tauf_" + std::to_string(i))) > 1.0)
        ++big;
  EXPECT_LE(big, 2);
}

// Found: a leader restarted without --start-at began again at seq 0 and was locked out (the
// follower stayed in safe-hold for 5 s after a 1 s outage).
TEST_F(FaultSuite, ALeaderRestartedWithoutStartAtIsAcceptedAgain) {
  const double duration = 9.0;
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, duration, kSets);
  Process l = start("teleop-leader", out + "/l1", duration, kSets);
  Process f = start("teleop-follower", out, duration, kSets);
  sleep_until_run_time(2.0);
  l.signal(SIGKILL);
  l.wait(5.0);
  sleep_until_run_time(3.0);
  // Without --start-at: its own origin, seq from 0.
  std::vector<std::string> argv{kBin + "/teleop-leader", "--config", kPaper, "--domain",
                                std::to_string(domain), "--duration", "4", "--out", out + "/l2",
                                "--quiet"};
  for (const std::string& s : kSets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  std::filesystem::create_directories(out + "/l2");
  Process l2(argv, out + "/l2/teleop-leader.log");
  EXPECT_EQ(l2.wait(duration + 20), 0) << l2.log();
  EXPECT_EQ(f.wait(duration + 20), 0) << f.log();
  EXPECT_EQ(c.wait(duration + 20), 0) << c.log();
  const json fj = read_json(out + "/follower.json");
  EXPECT_EQ(fj["sessions"], 2);
  EXPECT_EQ(fj["duplicate_peer_episodes"], 0);
  EXPECT_EQ(fj["safe_hold"]["watchdog"].get<int>() + fj["safe_hold"]["new_session"].get<int>(),
            1);
  const Csv fl = read_csv(out + "/follower.csv");
  // Coupled to the new leader again: engaged at full coupling for at least a second after
  // the restart, re-armed through the ramp.
  long coupled = 0;
  for (size_t k = 0; k < fl.rows.size(); ++k)
    if (fl.at(k, "t") > 3.0 && fl.at(k, "mode") == 1 && fl.at(k, "coupling") >= 1.0) ++coupled;
  EXPECT_GT(coupled, 1000);
  // The torque through the restart and the re-arm (until the new leader's own end, after
  // 7 s) changes no faster than in a clean batch run, plus the ramp's share.
  EXPECT_LT(max_step(fl, "tauf_", 2, 2500, 6500), 1.5 * batch_torque_step(9.0) + 0.05);
  // The new leader found the follower running (and holding): it coupled in through the
  // ramp too, with no step beyond a clean run's.
  const json l2j = read_json(out + "/l2/leader.json");
  EXPECT_EQ(l2j["safe_hold"]["peer_running"], 1);
  EXPECT_EQ(l2j["mode_at_end"], "engaged");
  EXPECT_LT(max_step(read_csv(out + "/l2/leader.csv"), "taul_", 2),
            1.5 * batch_torque_step(9.0, "taul_") + 0.05);
}

// Found: a leader with a channel but no follower ran the whole run "starting" at coupling 1
// against the configured initial follower state, received nothing, and exited 0.
TEST_F(FaultSuite, ALeaderWhoseFollowerNeverComesHoldsAndExits1) {
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, 2.0, kSets, {"--match-timeout", "5"});
  Process l = start("teleop-leader", out, 2.0, kSets);
  EXPECT_EQ(l.wait(30), teleop::kExitFailure) << l.log();
  EXPECT_NE(l.log().find("never heard from the follower"), std::string::npos) << l.log();
  c.signal(SIGTERM);
  c.wait(10);
  const json j = read_json(out + "/leader.json");
  EXPECT_EQ(j["fault"], "no_peer");
  EXPECT_EQ(j["safe_hold"]["no_peer"], 1);
  EXPECT_FALSE(j["peer_heard"].get<bool>());
  EXPECT_EQ(j["mode_at_end"], "safe-hold");
  // Held from max_delay (0.05 s) + watchdog (0.2 s) on.
  EXPECT_NEAR(first_time_in_mode(read_csv(out + "/leader.csv"), 2), 0.25, 0.005);
}

// Found: the samples lost while the channel was stopped for 2 s were counted nowhere.
TEST_F(FaultSuite, SamplesLostWhileTheChannelIsStoppedAreCounted) {
  run_with(6.0, [&](Three& p) {
    sleep_until_run_time(1.5);
    p.channel.signal(SIGSTOP);
    sleep_until_run_time(3.5);
    p.channel.signal(SIGCONT);
  });
  const json f = read_json(out + "/follower.json"), l = read_json(out + "/leader.json");
  const json ch = read_json(out + "/channel.json");
  // About 2 s of samples per direction never reached the endpoints: whatever the kernel
  // dropped before the channel could read it (the channel's upstream_lost) and what it read
  // 2 s late and dropped as out of bounds instead of releasing it stale.
  EXPECT_GT(f["lost"].get<int>(), 1500);
  EXPECT_GT(l["lost"].get<int>(), 1500);
  for (const char* d : {"forward", "backward"}) {
    const json& c = ch[d];
    EXPECT_GT(c["out_of_bounds"].get<int>() + c["upstream_lost"].get<int>(), 500) << d;
    EXPECT_GE((std::string(d) == "forward" ? f : l)["lost"].get<int>(),
              c["out_of_bounds"].get<int>() + c["upstream_lost"].get<int>())
        << d;
  }
  EXPECT_EQ(f["safe_hold"]["watchdog"], 1);
  EXPECT_EQ(f["mode_at_end"], "engaged");
}

// Already handled, kept so: the follower killed, the leader holds (watchdog) and still exits 0
// with every row written.
TEST_F(FaultSuite, AKilledFollowerLeavesTheLeaderInSafeHold) {
  const double duration = 4.0;
  start_at = realtime_now_ns() + 1'500'000'000;
  Process c = start("teleop-channel", out, duration, kSets);
  Process l = start("teleop-leader", out, duration, kSets);
  Process f = start("teleop-follower", out, duration, kSets);
  sleep_until_run_time(2.0);
  f.signal(SIGKILL);
  EXPECT_EQ(l.wait(duration + 20), 0) << l.log();
  EXPECT_EQ(c.wait(duration + 20), 0) << c.log();
  const json j = read_json(out + "/leader.json");
  EXPECT_EQ(j["safe_hold"]["watchdog"], 1);
  EXPECT_EQ(j["mode_at_end"], "safe-hold");
  EXPECT_EQ(j["fault"], "none");
  const Csv log = read_csv(out + "/leader.csv");
  EXPECT_EQ(static_cast<long>(log.rows.size()), j["ticks"].get<long>());
  EXPECT_NEAR(first_time_in_mode(log, 2, 1.0), 2.0 + 0.05 + 0.2, 0.1);
}

// Already handled, kept so: SIGSTOP/SIGCONT of the leader — the follower holds, re-arms when
// the leader resumes (the same session, its seq jumped), no duplicate, exit 0.
TEST_F(FaultSuite, ALeaderStoppedAndContinuedIsTheSameSessionAgain) {
  run_with(6.0, [&](Three& p) {
    sleep_until_run_time(1.5);
    p.leader.signal(SIGSTOP);
    sleep_until_run_time(2.5);
    p.leader.signal(SIGCONT);
  });
  const json f = read_json(out + "/follower.json");
  EXPECT_EQ(f["sessions"], 1);
  EXPECT_EQ(f["safe_hold"]["watchdog"], 1);
  EXPECT_EQ(f["duplicate_peer_episodes"], 0);
  EXPECT_EQ(f["mode_at_end"], "engaged");
  EXPECT_EQ(f["rejected"]["seq_window"], 0) << "a catching-up sender is within the window";
}

}  // namespace
