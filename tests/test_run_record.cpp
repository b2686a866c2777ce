// `teleop run --record` (issue 25; docs/recording.md, "From teleop run"): the recorder as one
// more process of the run writes DIR/run.mcap, read back here by the project's reader
// (mcap/mcap_reader.hpp) with every channel's count held to the programs' own; a recording
// that cannot be written stops alone and the run goes on.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "teleop/mcap/mcap_reader.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::shell_quote;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

// The serial DDS tests' domains: 200..230 from the pid, like test_run_logs' TeleopRun.
int test_domain(int offset) { return 200 + (static_cast<int>(getpid()) + offset) % 31; }

teleop::testing::CommandResult teleop_run(const fs::path& out, int domain,
                                          const std::string& extra) {
  return teleop::testing::run_command(
      "CYCLONEDDS_URI=" +
      shell_quote(std::string("file://") + TELEOP_SOURCE_DIR + "/config/dds/loopback.xml") + " " +
      shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " run " + shell_quote(kPaper) +
      " --duration 1.5 --quiet --record --domain " + std::to_string(domain) + " --out " +
      shell_quote(out.string()) + " " + extra);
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
  const auto r = teleop_run(out, test_domain(11), "");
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
  ASSERT_EQ(counts.size(), 6u) << r.output;
  for (const auto& [topic, n] : counts) EXPECT_GT(n, 0u) << topic;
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

TEST(TeleopRunRecord, AnUnwritableRecordingStopsAloneAndTheRunGoesOn) {
  teleop::testing::TempDir dir;
  const fs::path out = dir.path() / "run";
  fs::create_directories(out / "run.mcap" / "occupied");  // a directory where the file goes
  const auto r = teleop_run(out, test_domain(12), "");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("the recording stopped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("is a directory"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(out / "summary.json")) << r.output;
  EXPECT_TRUE(fs::exists(out / "afpd_d.csv")) << r.output;
}

}  // namespace
