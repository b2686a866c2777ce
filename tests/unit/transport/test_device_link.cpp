// The device boundary on the wire (issue 24; docs/devices.md): the links of
// transport/device_link.hpp over Cyclone DDS and Fast DDS on loopback, each vendor to itself and
// to the other, both ways. Every type round trip with its values (measured state, wrench,
// command, operating state to a late joiner), the receiver's fields (t_receive_ns, writer,
// names_match, the joint names and frame_id as sent), a sample over kMaxJoints or with a name
// over kMaxNameBytes from a raw Cyclone writer dropped and counted by either vendor's reader,
// names of kMaxNameBytes delivered whole, and other joint names delivered with names_match
// false.

#include <dds/dds.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <functional>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "dds_loopback_env.hpp"
#include "sensor_msgs/msg/JointState_.h"  // idlc's C of the wire IDL (the build's)
#include "teleop/transport/dds_error.hpp"
#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace {

using namespace std::chrono_literals;
using namespace teleop::transport;

// Domains 200..229, shared with test_fastdds_transport under the ctest lock of the DDS tests.
int fresh_domain() {
  static std::atomic<int> next{0};
  return 200 + static_cast<int>((getpid() + next.fetch_add(11)) % 30);
}

const std::vector<std::string> kNames = {"shoulder", "elbow", "wrist"};

DeviceEndpoint follower_side() {
  DeviceEndpoint w;
  w.pair = 3;
  w.side = "follower";
  w.joint_names = kNames;
  w.base_frame = "panda_link0";
  return w;
}

DeviceJoints measured(std::int64_t k) {
  DeviceJoints s;
  s.stamp_ns = 1'700'000'000'123'456'789 + k;
  s.n_position = s.n_velocity = s.n_effort = 3;
  for (int j = 0; j < 3; ++j) {
    s.position[static_cast<std::size_t>(j)] = 0.25 * (j + 1) + 1e-3 * static_cast<double>(k);
    s.velocity[static_cast<std::size_t>(j)] = -0.5 * (j + 1);
    s.effort[static_cast<std::size_t>(j)] = 1.5e-7 * (j + 1);
  }
  return s;
}

// Repeats send() every ms until take() returns true (discovery across vendors takes about a
// second: up to 10 s here).
template <class T>
bool until_taken(const std::function<void()>& send, const std::function<bool(T&)>& take, T& got) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < deadline) {
    send();
    std::this_thread::sleep_for(1ms);
    if (take(got)) return true;
  }
  return false;
}

void expect_names(const DeviceJoints& got, const std::vector<std::string>& want) {
  ASSERT_EQ(got.n_name, static_cast<int>(want.size()));
  for (std::size_t j = 0; j < want.size(); ++j) EXPECT_EQ(device_name(got.name[j]), want[j]);
}

struct Vendors {
  const char* device;    // the server link's transport
  const char* endpoint;  // the client link's transport
};
void PrintTo(const Vendors& v, std::ostream* os) { *os << v.device << " → " << v.endpoint; }

class DeviceWire : public ::testing::TestWithParam<Vendors> {
 protected:
  void SetUp() override {
    for (const char* t : {GetParam().device, GetParam().endpoint})
      if (!transport_built(t)) GTEST_SKIP() << t << " is not built";
    domain_ = fresh_domain();
    device_bus_ = make_bus(GetParam().device, BusOptions{domain_, 8});
    endpoint_bus_ = make_bus(GetParam().endpoint, BusOptions{domain_, 8});
  }
  int domain_ = 0;
  std::shared_ptr<Bus> device_bus_, endpoint_bus_;
};

TEST_P(DeviceWire, StateWrenchAndCommandRoundTripWithTheirValues) {
  auto server = make_device_server_link(device_bus_, follower_side());
  auto client = make_device_client_link(endpoint_bus_, follower_side());
  ASSERT_TRUE(client->wait_matched(10s));
  ASSERT_TRUE(server->wait_matched(10s));

  const DeviceJoints sent = measured(7);
  DeviceJoints got;
  ASSERT_TRUE(until_taken<DeviceJoints>([&] { server->publish_state(sent); },
                                        [&](DeviceJoints& o) { return client->take_state(o); },
                                        got));
  EXPECT_EQ(got.stamp_ns, sent.stamp_ns);
  ASSERT_EQ(got.n_position, 3);
  ASSERT_EQ(got.n_velocity, 3);
  ASSERT_EQ(got.n_effort, 3);
  for (std::size_t j = 0; j < 3; ++j) {
    EXPECT_EQ(got.position[j], sent.position[j]);
    EXPECT_EQ(got.velocity[j], sent.velocity[j]);
    EXPECT_EQ(got.effort[j], sent.effort[j]);
  }
  EXPECT_TRUE(got.names_match);
  expect_names(got, kNames);
  EXPECT_EQ(device_name(got.frame_id), "");
  EXPECT_NE(got.writer, 0u);
  EXPECT_GT(got.t_receive_ns, 0);

  DeviceWrench w;
  w.stamp_ns = -1'500'000'001;  // before the epoch: sec rounds down, nanosec stays positive
  w.force = {1.0, -2.0, 3.5};
  w.torque = {0.125, 0.0, -9.75};
  DeviceWrench wgot;
  ASSERT_TRUE(until_taken<DeviceWrench>([&] { server->publish_wrench(w); },
                                        [&](DeviceWrench& o) { return client->take_wrench(o); },
                                        wgot));
  EXPECT_EQ(wgot.stamp_ns, w.stamp_ns);
  EXPECT_EQ(wgot.force, w.force);
  EXPECT_EQ(wgot.torque, w.torque);
  EXPECT_EQ(device_name(wgot.frame_id), "panda_link0");  // the base frame, not the sample's
  EXPECT_NE(wgot.writer, 0u);

  DeviceJoints cmd;
  cmd.stamp_ns = sent.stamp_ns;  // the echo of the state it was computed from
  cmd.n_effort = 3;
  cmd.effort = {0.5, -0.25, 12.0};
  DeviceJoints cgot;
  ASSERT_TRUE(until_taken<DeviceJoints>([&] { client->send_command(cmd); },
                                        [&](DeviceJoints& o) { return server->take_command(o); },
                                        cgot));
  EXPECT_EQ(cgot.stamp_ns, cmd.stamp_ns);
  EXPECT_EQ(cgot.n_position, 0);
  EXPECT_EQ(cgot.n_velocity, 0);
  ASSERT_EQ(cgot.n_effort, 3);
  for (std::size_t j = 0; j < 3; ++j) EXPECT_EQ(cgot.effort[j], cmd.effort[j]);
  EXPECT_TRUE(cgot.names_match);
  expect_names(cgot, kNames);
  EXPECT_EQ(client->malformed(), 0u);
  EXPECT_EQ(server->malformed(), 0u);
}

TEST_P(DeviceWire, OperatingStateReachesALateJoiner) {
  auto server = make_device_server_link(device_bus_, follower_side());
  DeviceOperatingState s;
  s.stamp_ns = 42'000'000'007;
  s.state = DeviceState::kPaused;
  s.is_homed = true;
  ASSERT_TRUE(server->publish_operating_state(s));
  // Created after the only publish: transient-local delivers it on matching.
  std::atomic<int> n{0};
  DeviceOperatingState got;
  const std::string topic =
      ros_to_dds_topic(device_topic("/teleop", 3, "follower", kOperatingState));
  auto reader =
      device_bus(*endpoint_bus_).operating_state_reader(topic, [&](const DeviceOperatingState& o) {
        got = o;
        n.fetch_add(1);
      });
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (n.load() == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(5ms);
  reader.reset();
  ASSERT_EQ(n.load(), 1);
  EXPECT_EQ(got.stamp_ns, s.stamp_ns);
  EXPECT_EQ(got.state, DeviceState::kPaused);
  EXPECT_TRUE(got.is_homed);
  EXPECT_FALSE(got.is_busy);
}

TEST_P(DeviceWire, OtherJointNamesAreDeliveredAsNotMatching) {
  DeviceEndpoint other = follower_side();
  other.joint_names = {"a", "b", "c"};
  auto server = make_device_server_link(device_bus_, other);
  auto client = make_device_client_link(endpoint_bus_, follower_side());
  DeviceJoints got;
  ASSERT_TRUE(until_taken<DeviceJoints>([&] { server->publish_state(measured(1)); },
                                        [&](DeviceJoints& o) { return client->take_state(o); },
                                        got));
  EXPECT_FALSE(got.names_match);
  EXPECT_EQ(got.n_position, 3);
}

// Names of kMaxNameBytes (and a base frame as long) arrive whole and match; one byte more is
// refused when the link is made.
TEST_P(DeviceWire, NamesOfMaxNameBytesArriveWholeLongerAreRefused) {
  DeviceEndpoint w = follower_side();
  w.joint_names = {std::string(kMaxNameBytes, 'a'), std::string(kMaxNameBytes, 'b'), "c"};
  w.base_frame = std::string(kMaxNameBytes, 'f');
  auto server = make_device_server_link(device_bus_, w);
  auto client = make_device_client_link(endpoint_bus_, w);
  DeviceJoints got;
  ASSERT_TRUE(until_taken<DeviceJoints>([&] { server->publish_state(measured(1)); },
                                        [&](DeviceJoints& o) { return client->take_state(o); },
                                        got));
  EXPECT_TRUE(got.names_match);
  expect_names(got, w.joint_names);
  DeviceWrench wgot;
  ASSERT_TRUE(until_taken<DeviceWrench>([&] { server->publish_wrench(DeviceWrench{}); },
                                        [&](DeviceWrench& o) { return client->take_wrench(o); },
                                        wgot));
  EXPECT_EQ(device_name(wgot.frame_id), w.base_frame);
  EXPECT_EQ(client->malformed(), 0u);

  DeviceEndpoint long_name = follower_side();
  long_name.joint_names[1] = std::string(kMaxNameBytes + 1, 'x');
  EXPECT_THROW(make_device_server_link(device_bus_, long_name), DdsError);
  EXPECT_THROW(make_device_client_link(endpoint_bus_, long_name), DdsError);
  DeviceEndpoint long_frame = follower_side();
  long_frame.base_frame = std::string(kMaxNameBytes + 1, 'f');
  EXPECT_THROW(make_device_server_link(device_bus_, long_frame), DdsError);
}

// Writes m on the follower's measured_js from a raw Cyclone participant (the project's writers
// cannot send such a sample) until the client counted 5 malformed samples or 10 s passed; true
// if one was delivered.
bool write_raw_until_counted(int domain, DeviceClientLink& client,
                             const sensor_msgs_msg_dds__JointState_& m) {
  const dds_entity_t pp =
      dds_create_participant(static_cast<dds_domainid_t>(domain), nullptr, nullptr);
  EXPECT_GT(pp, 0);
  const std::string name = ros_to_dds_topic(device_topic("/teleop", 3, "follower", kMeasuredJs));
  const dds_entity_t tp =
      dds_create_topic(pp, &sensor_msgs_msg_dds__JointState__desc, name.c_str(), nullptr, nullptr);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  const dds_entity_t wr = dds_create_writer(pp, tp, q, nullptr);
  dds_delete_qos(q);
  EXPECT_GT(wr, 0);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  DeviceJoints got;
  bool delivered = false;
  while (client.malformed() < 5 && std::chrono::steady_clock::now() < deadline) {
    EXPECT_EQ(dds_write(wr, &m), DDS_RETCODE_OK);
    std::this_thread::sleep_for(2ms);
    delivered = delivered || client.take_state(got);
  }
  dds_delete(pp);
  return delivered;
}

// A name or a frame_id of kMaxNameBytes + 1: never delivered, counted by the endpoint's reader.
TEST_P(DeviceWire, NamesOverMaxNameBytesAreDroppedAndCounted) {
  std::string long_name(kMaxNameBytes + 1, 'n');
  for (const bool frame : {false, true}) {
    auto client = make_device_client_link(endpoint_bus_, follower_side());
    std::vector<char*> names = {const_cast<char*>("shoulder"), long_name.data(),
                                const_cast<char*>("wrist")};
    sensor_msgs_msg_dds__JointState_ m{};
    m.header.frame_id = frame ? long_name.data() : const_cast<char*>("");
    if (!frame) {
      m.name._buffer = names.data();
      m.name._length = m.name._maximum = static_cast<std::uint32_t>(names.size());
    }
    EXPECT_FALSE(write_raw_until_counted(domain_, *client, m)) << "frame " << frame;
    EXPECT_GE(client->malformed(), 5u) << "frame " << frame;
  }
}

// A JointState with kMaxJoints + 1 positions, written by a raw Cyclone participant (the
// project's writers cannot send one): never delivered, counted by the endpoint's reader.
TEST_P(DeviceWire, ArraysOverMaxJointsAreDroppedAndCounted) {
  auto client = make_device_client_link(endpoint_bus_, follower_side());
  std::vector<double> big(kMaxJoints + 1, 0.5);
  sensor_msgs_msg_dds__JointState_ m{};
  m.header.frame_id = const_cast<char*>("");
  m.position._buffer = big.data();
  m.position._length = m.position._maximum = static_cast<std::uint32_t>(big.size());
  EXPECT_FALSE(write_raw_until_counted(domain_, *client, m));
  EXPECT_GE(client->malformed(), 5u);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DeviceWire,
                         ::testing::Values(Vendors{kCycloneDds, kCycloneDds},
                                           Vendors{kFastDds, kFastDds},
                                           Vendors{kCycloneDds, kFastDds},
                                           Vendors{kFastDds, kCycloneDds}),
                         [](const ::testing::TestParamInfo<Vendors>& i) {
                           const auto tag = [](const char* t) -> std::string {
                             return std::string(t) == kFastDds ? "FastDds" : "Cyclone";
                           };
                           return tag(i.param.device) + "To" + tag(i.param.endpoint);
                         });

// The writers of the tick (the device's state, the endpoint's command) allocate nothing per
// publish in steady state beyond what the middleware's own write does; the peer is the other
// vendor, so the samples cross real sockets. Only the publishing thread's allocations count.
TEST(DeviceLinkAllocations, PublishStateAndSendCommandAllocateNothing) {
  for (const Vendors v : {Vendors{kCycloneDds, kFastDds}, Vendors{kFastDds, kCycloneDds}}) {
    if (!transport_built(kFastDds)) GTEST_SKIP() << "fastdds is not built";
    const int domain = fresh_domain();
    auto server =
        make_device_server_link(make_bus(v.device, BusOptions{domain, 8}), follower_side());
    auto client =
        make_device_client_link(make_bus(v.endpoint, BusOptions{domain, 8}), follower_side());
    DeviceJoints cmd;
    cmd.n_effort = 3;
    DeviceJoints got;
    int states = 0, commands = 0;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while ((states < 100 || commands < 100) && std::chrono::steady_clock::now() < deadline) {
      server->publish_state(measured(states));
      client->send_command(cmd);
      std::this_thread::sleep_for(1ms);
      while (client->take_state(got)) ++states;
      while (server->take_command(got)) ++commands;
    }
    ASSERT_GE(states, 100) << v.device << " → " << v.endpoint;
    ASSERT_GE(commands, 100) << v.endpoint << " → " << v.device;
    constexpr int kN = 1000;
    long state_allocs = 0, command_allocs = 0;
    teleop::testing::g_counting = true;
    for (int i = 0; i < kN; ++i) {
      const DeviceJoints s = measured(i);
      long before = teleop::testing::t_allocations;
      EXPECT_TRUE(server->publish_state(s));
      state_allocs += teleop::testing::t_allocations - before;
      before = teleop::testing::t_allocations;
      EXPECT_TRUE(client->send_command(cmd));
      command_allocs += teleop::testing::t_allocations - before;
      std::this_thread::sleep_for(200us);
      while (client->take_state(got) || server->take_command(got)) {
      }
    }
    teleop::testing::g_counting = false;
    // Cyclone 0.10's dds_write itself allocates twice per sample (its serialized sample,
    // docs/runtime.md): no more than that on Cyclone, none on Fast DDS.
    const auto budget = [&](const char* t) { return std::string(t) == kFastDds ? 0L : 2L * kN; };
    EXPECT_LE(state_allocs, budget(v.device)) << v.device << " publish_state, " << kN << " samples";
    EXPECT_LE(command_allocs, budget(v.endpoint)) << v.endpoint << " send_command, " << kN;
  }
}

TEST(DeviceLink, ABusWithoutDevicesAndBadEndpointsAreRefused) {
  DeviceEndpoint w = follower_side();
  w.side = "middle";
  auto bus = std::shared_ptr<Bus>(make_bus(kCycloneDds, BusOptions{fresh_domain(), 8}));
  EXPECT_THROW(make_device_client_link(bus, w), DdsError);
  w = follower_side();
  w.depth = 0;
  EXPECT_THROW(make_device_server_link(bus, w), DdsError);
  EXPECT_THROW(make_device_server_link(nullptr, follower_side()), DdsError);
}

}  // namespace
