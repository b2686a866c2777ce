// `teleop view`'s protocol pieces without sockets (docs/view.md): the decimation of a
// subscription on fake receive times, the messageData frame byte by byte, the client's
// requests, and the advertised channels against `teleop record`'s schemas.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "teleop/runtime/foxglove_feed.hpp"
#include "teleop/runtime/foxglove_protocol.hpp"

namespace teleop::runtime {
namespace {

constexpr std::int64_t kMs = 1'000'000;

int admitted(Decimator& d, std::uint64_t source, std::int64_t from_ns, std::int64_t step_ns,
             int n) {
  int k = 0;
  for (int i = 0; i < n; ++i) k += d.admit(source, from_ns + i * step_ns) ? 1 : 0;
  return k;
}

TEST(FoxgloveDecimator, OneKilohertzAtOneHundredHertzKeepsOneInTen) {
  Decimator d(100.0);
  EXPECT_EQ(admitted(d, 0, 0, kMs, 1000), 101);  // 1 s of 1 kHz: the bucket's two, then 99
}

TEST(FoxgloveDecimator, JitterDoesNotLowerTheAverageRate) {
  Decimator d(100.0);
  int k = 0;
  for (int i = 0; i < 1000; ++i) k += d.admit(0, i * kMs + (i % 3) * 300'000) ? 1 : 0;
  EXPECT_GE(k, 99);
  EXPECT_LE(k, 101);
}

TEST(FoxgloveDecimator, SlowerSourcesPassWholeAndEachSourceKeepsItsOwnRate) {
  Decimator d(100.0);
  int leader = 0, follower = 0;
  for (int i = 0; i < 10; ++i) {  // two 10 Hz senders 0.5 ms apart on one topic
    leader += d.admit(1, i * 100 * kMs) ? 1 : 0;
    follower += d.admit(2, i * 100 * kMs + kMs / 2) ? 1 : 0;
  }
  EXPECT_EQ(leader, 10);
  EXPECT_EQ(follower, 10);
}

TEST(FoxgloveDecimator, BunchedSamplesKeepTheRate) {
  Decimator d(100.0);
  int k = 0;  // 1 kHz delivered in bunches of 8 every 8 ms (one 8 ms late, then seven at once)
  for (int i = 0; i < 1000; ++i) k += d.admit(0, (i / 8) * 8 * kMs + (i % 8) * 10'000) ? 1 : 0;
  EXPECT_GE(k, 99);
  EXPECT_LE(k, 101);
}

TEST(FoxgloveDecimator, AtMostTwoAfterALullAndNoSilenceAfterAClockStep) {
  Decimator d(100.0);
  EXPECT_TRUE(d.admit(0, 0));
  EXPECT_TRUE(d.admit(0, 1000 * kMs));  // after 1 s without samples
  EXPECT_TRUE(d.admit(0, 1001 * kMs));  // the bucket's second
  EXPECT_FALSE(d.admit(0, 1002 * kMs));
  EXPECT_FALSE(d.admit(0, 1009 * kMs));
  EXPECT_TRUE(d.admit(0, 1010 * kMs));
  EXPECT_TRUE(d.admit(0, 500 * kMs));  // the clock stepped back 0.5 s: not silent
  EXPECT_LE(admitted(d, 0, 501 * kMs, kMs, 9), 1);
  EXPECT_TRUE(d.admit(0, 520 * kMs));
}

TEST(FoxgloveDecimator, RateZeroAdmitsAllAndNewSourcesAreBounded) {
  Decimator all(0.0);
  EXPECT_EQ(admitted(all, 0, 0, kMs, 50), 50);
  Decimator d(100.0);
  for (std::uint64_t s = 0; s < 10 * Decimator::kMaxSources; ++s) d.admit(s, 0);
  // The sources past the bound share one slot: the second of them at t=0 is held back.
  EXPECT_FALSE(d.admit(10 * Decimator::kMaxSources + 1, kMs));
}

TEST(FoxgloveFrame, MessageDataIsOpcodeSubscriptionTimeAndPayloadLittleEndian) {
  const std::uint8_t payload[] = {0x00, 0x01, 0x00, 0x00, 0xab};
  std::string f;
  message_data_frame(0x01020304u, 0x1122334455667788ull, payload, sizeof payload, f);
  ASSERT_EQ(f.size(), 1u + 4 + 8 + sizeof payload);
  const std::uint8_t expected_head[] = {0x01, 0x04, 0x03, 0x02, 0x01, 0x88, 0x77,
                                        0x66, 0x55, 0x44, 0x33, 0x22, 0x11};
  EXPECT_EQ(std::memcmp(f.data(), expected_head, sizeof expected_head), 0);
  EXPECT_EQ(std::memcmp(f.data() + 13, payload, sizeof payload), 0);
}

TEST(FoxgloveRequests, SubscribeAndUnsubscribeParseAndBadOnesSayWhy) {
  const ClientRequest s = parse_client_request(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":7,"channelId":5}]})");
  ASSERT_EQ(s.kind, ClientRequest::Kind::kSubscribe);
  ASSERT_EQ(s.subscribe.size(), 2u);
  EXPECT_EQ(s.subscribe[1], std::make_pair(7u, 5u));
  const ClientRequest u = parse_client_request(R"({"op":"unsubscribe","subscriptionIds":[0,7]})");
  ASSERT_EQ(u.kind, ClientRequest::Kind::kUnsubscribe);
  EXPECT_EQ(u.unsubscribe, (std::vector<std::uint32_t>{0, 7}));
  for (const char* bad :
       {"not json", "[1]", R"({"op":"subscribe"})",
        R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
        R"({"op":"unsubscribe","subscriptionIds":[4294967296]})", R"({"op":"advertise"})"}) {
    const ClientRequest r = parse_client_request(bad);
    EXPECT_EQ(r.kind, ClientRequest::Kind::kInvalid) << bad;
    EXPECT_FALSE(r.error.empty()) << bad;
  }
  EXPECT_NE(parse_client_request(R"({"op":"advertise"})").error.find("advertise"),
            std::string::npos);
}

TEST(FoxgloveChannels, AdvertiseNamesTheRecordersTopicsAndSchemas) {
  const std::vector<FeedChannel> channels = feed_channels({0, 3});
  // 4 state topics per pair, status, stats, then 9 boundary topics per pair.
  ASSERT_EQ(channels.size(), 28u);
  std::vector<FoxgloveChannel> fox;
  for (const FeedChannel& c : channels) fox.push_back(c.foxglove);
  const nlohmann::json a = nlohmann::json::parse(advertise_json(fox));
  EXPECT_EQ(a["op"], "advertise");
  ASSERT_EQ(a["channels"].size(), 28u);
  EXPECT_EQ(a["channels"][0]["topic"], "/teleop-pair-0/teleop/leader/state");
  EXPECT_EQ(a["channels"][5]["topic"], "/teleop-pair-3/teleop/follower/state");
  EXPECT_EQ(a["channels"][8]["topic"], "/teleop/status");
  EXPECT_EQ(a["channels"][9]["schemaName"], kChannelStatsType.name);
  EXPECT_EQ(a["channels"][10]["topic"], "/teleop/pair0/leader/measured_js");
  EXPECT_EQ(a["channels"][10]["schemaName"], "sensor_msgs/msg/JointState");
  EXPECT_EQ(a["channels"][15]["topic"], "/teleop/pair0/follower/measured_cf");
  EXPECT_EQ(a["channels"][15]["schemaName"], "geometry_msgs/msg/WrenchStamped");
  EXPECT_EQ(a["channels"][27]["topic"], "/teleop/pair3/follower/joint_states");
  EXPECT_FALSE(channels[0].is_boundary);
  EXPECT_TRUE(channels[27].is_boundary);
  EXPECT_EQ(channels[27].dds_topic, "rt/teleop/pair3/follower/joint_states");
  EXPECT_EQ(feed_channels({0}, "/lab/arm")[6].foxglove.topic, "/lab/arm/pair0/leader/measured_js");
  for (std::size_t i = 0; i < 28; ++i) {
    EXPECT_EQ(a["channels"][i]["id"], i + 1);
    EXPECT_EQ(a["channels"][i]["encoding"], "cdr");
    EXPECT_EQ(a["channels"][i]["schemaEncoding"], "ros2msg");
  }
  EXPECT_EQ(a["channels"][0]["schema"], kStateSampleType.definition);
  const nlohmann::json info = nlohmann::json::parse(server_info_json("teleop view", "42"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_TRUE(info["capabilities"].empty());
}

}  // namespace
}  // namespace teleop::runtime
