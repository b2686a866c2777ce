// The device boundary's contract pieces (docs/devices.md): the topic names, the `device`
// keys of a scenario, and the one check every sample crossing the boundary passes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/runtime/device_check.hpp"
#include "teleop/transport/device_link.hpp"

namespace {

using teleop::runtime::DeviceCheckLimits;
using teleop::runtime::DeviceReject;
using teleop::runtime::DeviceSampleCheck;
using teleop::transport::DeviceJoints;

TEST(DeviceTopics, RosNamesAndTheirDdsTopics) {
  using teleop::transport::device_topic;
  using teleop::transport::ros_to_dds_topic;
  EXPECT_EQ(device_topic("/teleop", 0, "follower", "measured_js"),
            "/teleop/pair0/follower/measured_js");
  EXPECT_EQ(device_topic("/", 3, "leader", "servo_jf"), "/pair3/leader/servo_jf");
  EXPECT_EQ(device_topic("/lab/a/", 1, "leader", "joint_states"),
            "/lab/a/pair1/leader/joint_states");
  EXPECT_EQ(ros_to_dds_topic("/teleop/pair0/follower/measured_js"),
            "rt/teleop/pair0/follower/measured_js");
  EXPECT_STREQ(teleop::transport::device_state_name(teleop::transport::DeviceState::kEnabled),
               "ENABLED");
}

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

std::string error_of(const std::vector<std::string>& sets) {
  try {
    (void)teleop::config::load_scenario(kPaper, sets);
  } catch (const teleop::config::ConfigError& e) {
    const std::string what = e.what();
    return what.rfind(kPaper + ": ", 0) == 0 ? what.substr(kPaper.size() + 2) : what;
  }
  return "(no error)";
}

TEST(DeviceConfig, DefaultsAndKeys) {
  const auto plain = teleop::config::load_scenario(kPaper, {});
  EXPECT_FALSE(plain.device.leader_external);
  EXPECT_FALSE(plain.device.follower_external);
  EXPECT_EQ(plain.device.command_delay_ticks, 1);
  const auto s = teleop::config::load_scenario(
      kPaper, {"device={\"follower\":\"external\",\"command_delay_ticks\":2,"
               "\"namespace\":\"/lab_1/rig\",\"joint_states_rate\":0}"});
  EXPECT_FALSE(s.device.external(teleop::control::Role::kLeader));
  EXPECT_TRUE(s.device.external(teleop::control::Role::kFollower));
  EXPECT_EQ(s.device.command_delay_ticks, 2);
  EXPECT_EQ(s.device.ros_namespace, "/lab_1/rig");
  EXPECT_EQ(s.device.joint_states_rate, 0.0);
}

TEST(DeviceConfig, BadValuesNameTheField) {
  EXPECT_EQ(error_of({"device={\"leader\":\"outside\"}"}).rfind("device.leader: ", 0), 0u);
  EXPECT_EQ(
      error_of({"device={\"command_delay_ticks\":11}"}).rfind("device.command_delay_ticks: ", 0),
      0u);
  EXPECT_EQ(error_of({"device={\"phase\":1}"}).rfind("device.phase: ", 0), 0u);
  EXPECT_EQ(error_of({"device={\"state_timeout\":0}"}).rfind("device.state_timeout: ", 0), 0u);
  for (const char* ns : {"teleop", "/teleop/", "/9lab", "/a//b", "/a b", "/a__b", ""})
    EXPECT_EQ(error_of({std::string("device={\"namespace\":\"") + ns + "\"}"})
                  .rfind("device.namespace: expected a ROS 2 namespace", 0),
              0u)
        << ns;
  EXPECT_EQ(error_of({"device={\"namespace\":\"/\"}"}), "(no error)");
  EXPECT_EQ(error_of({"device={\"rate\":1}"}).rfind("device.rate: ", 0), 0u);
}

constexpr std::int64_t kNow = 1'800'000'000'000'000'000;  // ns

DeviceCheckLimits state_limits() {
  DeviceCheckLimits l;
  l.dof = 2;
  l.is_state = true;
  l.position_limit = 6.3;
  l.velocity_limit = 100.0;
  l.effort_limit = 1e4;
  l.max_age = 0.005;
  l.takeover_after = 0.02;
  return l;
}

DeviceJoints state(std::int64_t stamp, std::uint64_t writer = 7) {
  DeviceJoints s;
  s.stamp_ns = stamp;
  s.n_position = s.n_velocity = s.n_effort = 2;
  s.position = {0.1, -0.2};
  s.velocity = {0.5, 0.0};
  s.effort = {1.0, 2.0};
  s.writer = writer;
  return s;
}

TEST(DeviceSampleCheck, AcceptsAGoodStreamAndCountsEachReason) {
  DeviceSampleCheck c(state_limits());
  EXPECT_TRUE(c.accept(state(kNow), kNow));
  EXPECT_TRUE(c.accept(state(kNow + 1'000'000), kNow + 1'000'000));
  DeviceJoints s = state(kNow + 2'000'000);
  s.n_velocity = 1;
  EXPECT_FALSE(c.accept(s, kNow + 2'000'000));
  s = state(kNow + 2'000'000);
  s.names_match = false;
  EXPECT_FALSE(c.accept(s, kNow + 2'000'000));
  s = state(kNow + 2'000'000);
  s.velocity[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(c.accept(s, kNow + 2'000'000));
  s = state(kNow + 2'000'000);
  s.position[0] = 7.0;
  EXPECT_FALSE(c.accept(s, kNow + 2'000'000));
  EXPECT_FALSE(c.accept(state(kNow + 2'000'000, 8), kNow + 2'000'000));  // second sender
  EXPECT_FALSE(c.accept(state(kNow + 1'000'000), kNow + 2'000'000));     // not newer
  EXPECT_FALSE(c.accept(state(kNow - 4'000'000), kNow + 2'000'000));     // 6 ms old
  EXPECT_FALSE(c.accept(state(kNow + 8'000'000), kNow + 2'000'000));     // 6 ms ahead
  EXPECT_EQ(c.accepted(), 2u);
  for (DeviceReject r : {DeviceReject::kSize, DeviceReject::kNames, DeviceReject::kNonFinite,
                         DeviceReject::kRange, DeviceReject::kSecondSender})
    EXPECT_EQ(c.rejected(r), 1u) << teleop::runtime::device_reject_name(r);
  EXPECT_EQ(c.rejected(DeviceReject::kStale), 3u);
  EXPECT_EQ(c.rejected_total(), 8u);
  EXPECT_EQ(c.last_stamp(), kNow + 1'000'000);
}

TEST(DeviceSampleCheck, ASilentSenderMayBeReplaced) {
  DeviceSampleCheck c(state_limits());
  ASSERT_TRUE(c.accept(state(kNow), kNow));
  // 25 ms later, past takeover_after: a restarted device (another writer) takes over.
  const std::int64_t later = kNow + 25'000'000;
  EXPECT_TRUE(c.accept(state(later, 9), later));
  EXPECT_FALSE(c.accept(state(later + 1'000'000, 7), later + 1'000'000));
  EXPECT_EQ(c.rejected(DeviceReject::kSecondSender), 1u);
}

TEST(DeviceSampleCheck, CommandsCarryEffortOnly) {
  DeviceCheckLimits l = state_limits();
  l.is_state = false;
  DeviceSampleCheck c(l);
  DeviceJoints cmd;
  cmd.stamp_ns = kNow;
  cmd.n_effort = 2;
  cmd.effort = {3.0, -4.0};
  cmd.writer = 1;
  cmd.position[0] = std::numeric_limits<double>::quiet_NaN();  // not sent: not checked
  EXPECT_TRUE(c.accept(cmd, kNow));
  cmd.stamp_ns += 1'000'000;
  cmd.n_position = 2;  // a command with positions is not an effort command
  EXPECT_FALSE(c.accept(cmd, kNow + 1'000'000));
  cmd.n_position = 0;
  cmd.effort[1] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(c.accept(cmd, kNow + 1'000'000));
  cmd.effort[1] = -2e4;
  EXPECT_FALSE(c.accept(cmd, kNow + 1'000'000));
  EXPECT_EQ(c.rejected(DeviceReject::kSize), 1u);
  EXPECT_EQ(c.rejected(DeviceReject::kNonFinite), 1u);
  EXPECT_EQ(c.rejected(DeviceReject::kRange), 1u);
}

}  // namespace
