// The actuators' saturation counts of a distributed run (docs/models.md §7; docs/runtime.md,
// "Files"): each endpoint writes its own in <role>.json, `teleop run` merges both into
// summary.json as `teleop sim` has them, and the counts agree with `teleop sim`'s.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_support.hpp"

namespace {

using nlohmann::json;
using teleop::testing::run_teleop;
using teleop::testing::shell_quote;

const std::string kPaper = shell_quote(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json");
// The leader's joints at 1.5 N·m (the paper asks up to 9.3) and its device at 0.01 N (the
// sensor's 0.05 N offset already exceeds it): both limits act from the start.
const std::string kLimits =
    " --controller pd_d_e --duration 3 --quiet"
    " --set leader.robot.max_torque=1.5 --set leader.robot.max_force=0.01";

json read_json(const std::string& path) {
  std::ifstream in(path);
  return json::parse(in);
}

TEST(ActuatorLimitsRun, EndpointsCountAndRunMergesLikeSim) {
  teleop::testing::TempDir dir;
  const std::string out = dir.path().string();
  const auto sim = run_teleop("sim " + kPaper + kLimits + " --out " + shell_quote(out + "/sim"));
  ASSERT_EQ(sim.code, 0) << sim.output;
  // A domain of its own (150..199), on loopback.
  const int domain = 150 + static_cast<int>(getpid() % 50);
  const auto run = run_teleop(
      "run " + kPaper + kLimits + " --domain " + std::to_string(domain) + " --dds-config " +
      shell_quote(std::string(TELEOP_SOURCE_DIR) + "/config/dds/loopback.xml") + " --out " +
      shell_quote(out + "/run"));
  ASSERT_EQ(run.code, 0) << run.output;
  const json leader = read_json(out + "/run/leader.json")["saturation"];
  const json follower = read_json(out + "/run/follower.json")["saturation"];
  const json merged = read_json(out + "/run/summary.json")["controllers"]["pd_d_e"]["saturation"];
  const json batch = read_json(out + "/sim/summary.json")["controllers"]["pd_d_e"]["saturation"];
  EXPECT_EQ(merged["leader"], leader) << merged.dump();
  EXPECT_EQ(merged["follower"], follower) << merged.dump();
  EXPECT_FALSE(follower.contains("force_ticks")) << follower.dump();
  // Every tick renders the clipped force, in both; the torque ticks agree as the
  // trajectories do (the distributed run sees up to one tick more delay).
  const long ticks = read_json(out + "/run/leader.json")["ticks"].get<long>();
  EXPECT_EQ(leader["force_ticks"].get<long>(), ticks);
  EXPECT_EQ(batch["leader"]["force_ticks"].get<long>(), 3001);
  const double a = batch["leader"]["torque_ticks"].get<double>();
  const double b = leader["torque_ticks"].get<double>();
  EXPECT_GT(a, 1000.0);
  EXPECT_NEAR(b, a, 0.05 * a);
  EXPECT_EQ(follower["torque_ticks"], batch["follower"]["torque_ticks"]);
}

}  // namespace
