// `teleop run --record` (issue 25; docs/recording.md, "From teleop run"): the recorder as one
// more process of the run writes DIR/run.mcap, read back here by the project's reader
// (mcap/mcap_reader.hpp) with every channel's count held to the programs' own; a recording
// that cannot be written stops alone and the run goes on.
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "teleop/mcap/mcap_reader.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::shell_quote;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

// The serial DDS tests' domains: 200..230 from the pid, like test_run_logs' TeleopRun.
int test_domain(int offset) { return 200 + (static_cast<int>(getpid()) + offset) % 31; }

teleop::testing::CommandResult teleop_run(const fs::path& out, int domain,
                                          const std::string& duration = "1.5",
                                          const std::string& extra = "") {
  return teleop::testing::run_command(
      "CYCLONEDDS_URI=" +
      shell_quote(std::string("file://") + TELEOP_SOURCE_DIR + "/config/dds/loopback.xml") + " " +
      shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " run " + shell_quote(kPaper) +
      " --duration " + duration + " --quiet --record --domain " + std::to_string(domain) +
      " --out " + shell_quote(out.string()) + extra);
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

// Best effort on loopback: what the recorder missed is at most what the check of
// tests/js/check_recording.js allows, never more than the program counted.
void expect_near_count(std::uint64_t recorded, double program, const std::string& what) {
  EXPECT_LE(static_cast<double>(recorded), program) << what;
  EXPECT_GE(static_cast<double>(recorded), program - std::max(5.0, 0.01 * program)) << what;
}

TEST(TeleopRunRecord, RunMcapHoldsEveryChannelWithTheProgramsCounts) {
  teleop::testing::TempDir dir;
  const fs::path out = dir.path() / "run";
  const auto r = teleop_run(out, test_domain(11));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote " + (out / "run.mcap").string() + ": "), std::string::npos)
      << r.output;
  const teleop::mcap::ReadResult rec =
      teleop::mcap::read_mcap_file((out / "run.mcap").string(), {});
  ASSERT_TRUE(rec.ok()) << rec.error;
  EXPECT_TRUE(rec.summary) << "closed by SIGINT: the summary must be there";
  EXPECT_EQ(rec.profile, "ros2");
  std::map<std::string, std::uint64_t> counts;
  for (const auto& [id, c] : rec.channels) {
    const auto it = rec.counts.find(id);
    counts[c.topic] = it == rec.counts.end() ? 0 : it->second;
  }
  // The six topics of the programs and each endpoint's joint_states (no device in this run:
  // no other boundary topic).
  ASSERT_EQ(counts.size(), 8u) << r.output;
  for (const auto& [topic, n] : counts) EXPECT_GT(n, 0u) << topic;
  for (const char* side : {"leader", "follower"}) {
    const nlohmann::json js =
        read_json(out / (std::string(side) + ".json"))["device"]["joint_states"];
    expect_near_count(counts["/teleop/pair0/" + std::string(side) + "/joint_states"],
                      js["published"].get<double>(), std::string(side) + "'s joint_states");
  }
  const nlohmann::json ch = read_json(out / "channel.json");
  const std::string p = "/teleop-pair-0/teleop/";
  for (const auto& [side, dir_name] :
       {std::pair<std::string, const char*>{"leader", "forward"}, {"follower", "backward"}}) {
    const nlohmann::json& d = ch[dir_name];
    expect_near_count(counts[p + side + "/state"],
                      d["received"].get<double>() + d["upstream_lost"].get<double>(),
                      side + "/state against the channel's received + upstream_lost");
    expect_near_count(counts[p + side + "/state/delayed"], d["forwarded"].get<double>(),
                      side + "/state/delayed against the channel's forwarded");
  }
  // The programs' own files are still the run's results.
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_TRUE(fs::exists(out / "recorder.log"));
}

// With DDS Security the recorder joins as `recorder`, the read-only identity `teleop pki init`
// issues (docs/security.md, "Permissions of each program"): every channel is recorded, the
// device boundary's too (a run with both devices external; controller.B = 1 as
// test_device_runs has it behind the boundary).
TEST(TeleopRunRecord, ASecureRunIsRecordedByTheReadOnlyIdentity) {
  teleop::testing::TempDir dir;
  const fs::path out = dir.path() / "run";
  const auto r =
      teleop_run(out, test_domain(14), "2", " --secure --device both --set controller.B=1");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(r.output.find("the recording stopped"), std::string::npos) << r.output;
  const teleop::mcap::ReadResult rec =
      teleop::mcap::read_mcap_file((out / "run.mcap").string(), {});
  ASSERT_TRUE(rec.ok()) << rec.error << "\n" << r.output;
  // The programs' six and the nine boundary topics: the identity reads rt/ too.
  ASSERT_EQ(rec.channels.size(), 15u) << r.output;
  for (const auto& [id, c] : rec.channels) {
    const auto it = rec.counts.find(id);
    EXPECT_GT(it == rec.counts.end() ? 0u : it->second, 0u) << c.topic;
  }
}

TEST(TeleopRunRecord, AnUnwritableRecordingStopsAloneAndTheRunGoesOn) {
  teleop::testing::TempDir dir;
  const fs::path out = dir.path() / "run";
  fs::create_directories(out / "run.mcap" / "occupied");  // a directory where the file goes
  const auto r = teleop_run(out, test_domain(12));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the recording stopped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("is a directory"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out / "summary.json")) << r.output;
  EXPECT_TRUE(fs::exists(out / "afpd_d.csv")) << r.output;
}

// The pid of the `teleop record` whose command line names `out`, or -1.
pid_t recorder_of(const fs::path& out) {
  const std::string want = (out / "run.mcap").string();
  for (const fs::directory_entry& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (char& c : cmdline) c = c == '\0' ? ' ' : c;
    if (cmdline.find(" record ") != std::string::npos && cmdline.find(want) != std::string::npos)
      return static_cast<pid_t>(std::stoi(name));
  }
  return -1;
}

// A recorder that dies during the run (SIGKILL at about t = 1 s): the run ends as it would
// have, says the recording stopped, and what the recorder had closed is still readable.
TEST(TeleopRunRecord, ARecorderKilledMidRunDoesNotStopTheRun) {
  teleop::testing::TempDir dir;
  const fs::path out = dir.path() / "run";
  teleop::testing::CommandResult r;
  std::thread run([&] { r = teleop_run(out, test_domain(13), "4"); });
  pid_t rec = -1;
  for (int i = 0; i < 200 && rec < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    rec = recorder_of(out);
  }
  if (rec > 0) {
    std::this_thread::sleep_for(std::chrono::seconds(3));
    ::kill(rec, SIGKILL);
  }
  run.join();
  ASSERT_GT(rec, 0) << "no teleop record for " << out << "\n" << r.output;
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the recording stopped: teleop record was killed by signal 9"),
            std::string::npos)
      << r.output;
  EXPECT_TRUE(fs::exists(out / "summary.json")) << r.output;
  const teleop::mcap::ReadResult cut =
      teleop::mcap::read_mcap_file((out / "run.mcap").string(), {});
  EXPECT_FALSE(cut.ok());  // no summary: cut by the kill
  EXPECT_GT(cut.messages, 100u) << cut.error;
}

// The recorder of a run runs SCHED_FIFO (--recorder-priority, default 10), every thread of it
// (DDS's receive threads and the writer thread inherit the main thread's policy), as the
// kernel reports while the run goes on; with --recorder-priority 0 it runs SCHED_OTHER.
void expect_recorder_policy(int priority, int domain) {
  teleop::testing::TempDir dir;
  const fs::path out = dir.path() / "run";
  teleop::testing::CommandResult r;
  std::thread run([&] {
    r = teleop_run(out, domain, "3", " --recorder-priority " + std::to_string(priority));
  });
  pid_t rec = -1;
  for (int i = 0; i < 300 && rec < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    rec = recorder_of(out);
  }
  int threads = 0, matching = 0;
  if (rec > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // its bus and writer exist
    const fs::path tasks = fs::path("/proc") / std::to_string(rec) / "task";
    std::error_code ec;
    for (const fs::directory_entry& e : fs::directory_iterator(tasks, ec)) {
      const pid_t tid = static_cast<pid_t>(std::stoi(e.path().filename().string()));
      sched_param sp{};
      const int policy = sched_getscheduler(tid);
      if (policy < 0 || sched_getparam(tid, &sp) != 0) continue;  // ended meanwhile
      ++threads;
      if (priority > 0 ? policy == SCHED_FIFO && sp.sched_priority == priority
                       : policy == SCHED_OTHER)
        ++matching;
    }
  }
  run.join();
  ASSERT_GT(rec, 0) << "no teleop record for " << out << "\n" << r.output;
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_GT(threads, 2) << "the recorder's main, writer and DDS threads";
  EXPECT_EQ(matching, threads) << "threads of the recorder with the policy asked for";
  std::ifstream in(out / "recorder.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string line = priority > 0 ? " threads SCHED_FIFO " + std::to_string(priority)
                                        : "scheduling: normal (SCHED_OTHER)";
  EXPECT_NE(log.find(line), std::string::npos) << log;
}

TEST(TeleopRunRecord, TheRecorderOfARunIsSchedFifoInEveryThread) {
  expect_recorder_policy(10, test_domain(15));
}

TEST(TeleopRunRecord, RecorderPriorityZeroIsNormalScheduling) {
  expect_recorder_policy(0, test_domain(16));
}

}  // namespace
