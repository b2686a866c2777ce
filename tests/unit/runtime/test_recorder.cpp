// runtime::Recorder over a fake transport::Bus (docs/recording.md): every sample a handler
// delivers is written or counted as dropped, the file reads back with what was written, and
// the CDR of a state sample has Fast CDR's layout.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "teleop/mcap/cdr_reader.hpp"
#include "teleop/mcap/mcap_reader.hpp"
#include "teleop/runtime/recorder.hpp"
#include "teleop/transport/dds_error.hpp"

namespace {

namespace fs = std::filesystem;
using namespace teleop;

class NoSub : public transport::Subscription {
 public:
  int matched() const override { return 1; }
};

/// The boundary's readers the recorder makes, by DDS topic (writers: none needed).
class FakeDeviceBus : public transport::DeviceBus {
 public:
  std::map<std::string, transport::JointsHandler> joints;
  std::map<std::string, transport::WrenchHandler> wrench;
  std::map<std::string, transport::OperatingStateHandler> op;
  std::map<std::string, transport::DeviceQos> qos;
  std::unique_ptr<transport::JointsWriter> joints_writer(const std::string&,
                                                         const std::vector<std::string>&,
                                                         transport::DeviceQos) override {
    return nullptr;
  }
  std::unique_ptr<transport::Subscription> joints_reader(const std::string& topic,
                                                         const std::vector<std::string>&,
                                                         transport::DeviceQos q,
                                                         transport::JointsHandler h) override {
    joints[topic] = std::move(h);
    qos[topic] = q;
    return std::make_unique<NoSub>();
  }
  std::unique_ptr<transport::WrenchWriter> wrench_writer(const std::string&,
                                                         const std::string&) override {
    return nullptr;
  }
  std::unique_ptr<transport::Subscription> wrench_reader(const std::string& topic,
                                                         transport::WrenchHandler h) override {
    wrench[topic] = std::move(h);
    return std::make_unique<NoSub>();
  }
  std::unique_ptr<transport::OperatingStateWriter> operating_state_writer(
      const std::string&) override {
    return nullptr;
  }
  std::unique_ptr<transport::Subscription> operating_state_reader(
      const std::string& topic, transport::OperatingStateHandler h) override {
    if (topic.find("leader") != std::string::npos)  // as DDS Security refusing the reader
      throw transport::DdsError("DDS: reader on " + topic + ": not allowed");
    op[topic] = std::move(h);
    return std::make_unique<NoSub>();
  }
};

/// Keeps the handlers the recorder registers, so the test can call them as the transport would.
class FakeBus : public transport::Bus {
 public:
  FakeDeviceBus* boundary = nullptr;  // device(): none unless a test sets one
  transport::DeviceBus* device() noexcept override { return boundary; }
  std::vector<std::pair<std::string, transport::StateHandler>> state;
  transport::StatusHandler status;
  transport::StatsHandler stats;
  std::unique_ptr<transport::StateWriter> state_writer(const std::string&,
                                                       const std::string&) override {
    return nullptr;
  }
  std::unique_ptr<transport::Subscription> state_reader(const std::string& topic,
                                                        const std::string& partition,
                                                        transport::StateHandler h) override {
    state.emplace_back(partition + "/" + topic, std::move(h));
    return std::make_unique<NoSub>();
  }
  std::unique_ptr<transport::StatusWriter> status_writer() override { return nullptr; }
  std::unique_ptr<transport::Subscription> status_reader(transport::StatusHandler h) override {
    status = std::move(h);
    return std::make_unique<NoSub>();
  }
  std::unique_ptr<transport::StatsWriter> stats_writer() override { return nullptr; }
  std::unique_ptr<transport::Subscription> stats_reader(transport::StatsHandler h) override {
    stats = std::move(h);
    return std::make_unique<NoSub>();
  }
};

transport::WireState sample(std::int64_t seq) {
  transport::WireState s;
  s.seq = seq;
  s.t_send_ns = 1000 + seq;
  s.t_receive_ns = 2000 + seq;
  s.n_joints = 2;
  s.n_force = 1;
  s.q[0] = 0.5 * static_cast<double>(seq);
  return s;
}

// The options of a recorder writing to a file of this process in the temporary directory.
runtime::RecorderOptions temp_recording(const std::string& stem) {
  runtime::RecorderOptions o;
  o.out = (fs::temp_directory_path() / (stem + std::to_string(getpid()) + ".mcap")).string();
  return o;
}

TEST(Recorder, EverySampleIsWrittenOrCountedAsDroppedAndReadsBack) {
  FakeBus bus;
  runtime::RecorderOptions o = temp_recording("teleop_recorder_");
  const std::string path = o.out;
  o.pairs = {0, 3};
  o.queue_capacity = 16;  // small: a burst overflows it
  runtime::Recorder rec(bus, o);
  ASSERT_EQ(bus.state.size(), 8u);  // four state topics per pair
  EXPECT_EQ(bus.state[4].first, "teleop-pair-3/teleop/leader/state");
  for (std::int64_t i = 0; i < 5000; ++i) bus.state[0].second(sample(i));
  bus.status(transport::StatusReport{"leader", 0, 1, 0.5, 1.0, 0.01, 0.0, 7});
  bus.stats(transport::ChannelStatsReport{});
  rec.stop();
  const runtime::RecorderReport r = rec.report();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const runtime::RecordedChannel& leader = r.channels[0];
  EXPECT_EQ(leader.topic, "/teleop-pair-0/teleop/leader/state");
  EXPECT_EQ(leader.received, 5000u);
  EXPECT_EQ(leader.written + leader.dropped, 5000u);
  EXPECT_GT(leader.written, 0u);
  std::int64_t last_seq = -1;
  std::uint64_t log0 = 0, pub0 = 0;
  const mcap::ReadResult back = mcap::read_mcap_file(path, [&](const mcap::MessageView& m) {
    if (m.channel != 1) return;
    std::memcpy(&last_seq, m.data + 4 + 16, 8);  // seq after pair, role and session
    if (log0 == 0) log0 = m.log_time, pub0 = m.publish_time;
  });
  ASSERT_TRUE(back.ok()) << back.error;
  EXPECT_TRUE(back.summary);
  EXPECT_EQ(back.counts.at(1), leader.written);
  EXPECT_EQ(back.messages, r.messages);
  EXPECT_EQ(back.channels.size(), 10u);
  EXPECT_EQ(back.channels.rbegin()->second.topic, "/teleop/channel/stats");
  EXPECT_EQ(log0 - pub0, 1000u);  // log_time the receive time, publish_time t_send_ns
  EXPECT_GE(last_seq, 0);
  fs::remove(path);
}

// The seqs a state sender used that never reached the recorder: the gaps between the ones it
// got, per session (a restarted sender starts over), reordered ones filling none.
TEST(Recorder, CountsTheSeqsThatNeverArrivedPerSession) {
  FakeBus bus;
  const runtime::RecorderOptions o = temp_recording("teleop_recorder_gaps_");
  runtime::Recorder rec(bus, o);
  auto deliver = [&](std::size_t topic, std::uint64_t session, std::int64_t seq) {
    transport::WireState s = sample(seq);
    s.session = session;
    bus.state[topic].second(s);
  };
  for (const std::int64_t k : {100, 101, 104, 103, 105, 110}) deliver(0, 7, k);  // 2 + 4 missed
  for (const std::int64_t k : {3, 4, 6}) deliver(0, 8, k);                       // restarted: 1
  for (const std::int64_t k : {0, 1, 2}) deliver(2, 7, k);                       // none
  rec.stop();
  const runtime::RecorderReport r = rec.report();
  EXPECT_EQ(r.channels[0].missed, 7u);
  EXPECT_EQ(r.channels[0].received, 9u);
  EXPECT_EQ(r.channels[2].missed, 0u);
  EXPECT_EQ(r.channels[1].missed, 0u);
  fs::remove(o.out);
}

TEST(Recorder, StateSampleCdrHasFastCdrAlignment) {
  std::uint8_t buf[runtime::kMaxCdrBytes];
  transport::WireState s = sample(9);
  s.force[0] = -2.5;
  s.wave[1] = 0.75;
  s.energy = 3.25;
  const std::size_t n = runtime::encode_cdr(s, buf, sizeof buf);
  // pair 0..4, wire_version 4, role 6, session 8, seq 16 ... echo_hold 48, mode 56, q: count
  // 60, values 64; qd: count 80, values 88; tau: count 104, values 112; force: count 128,
  // value 136; wave: count 144, values 152; energy 168.
  ASSERT_EQ(n, 4u + 176u);
  std::uint16_t version = 0;
  std::memcpy(&version, buf + 4 + 4, 2);
  EXPECT_EQ(version, transport::kWireVersion);
  std::int64_t seq = 0;
  std::memcpy(&seq, buf + 4 + 16, 8);
  EXPECT_EQ(seq, 9);
  std::uint32_t count = 0;
  std::memcpy(&count, buf + 4 + 128, 4);
  EXPECT_EQ(count, 1u);
  double f = 0;
  std::memcpy(&f, buf + 4 + 136, 8);
  EXPECT_EQ(f, -2.5);
  std::memcpy(&count, buf + 4 + 144, 4);
  EXPECT_EQ(count, 2u);  // one wave per joint
  std::memcpy(&f, buf + 4 + 160, 8);
  EXPECT_EQ(f, 0.75);
  std::memcpy(&f, buf + 4 + 168, 8);
  EXPECT_EQ(f, 3.25);
  transport::WireState big = sample(1);
  big.n_joints = transport::kMaxJoints;
  big.n_force = transport::kMaxForce;
  EXPECT_EQ(runtime::encode_cdr(big, buf, sizeof buf), 1180u);  // the largest fits
  EXPECT_LE(1180u, sizeof buf);
}

// "type name" per field of one struct of idl/teleop.idl, in ROS 2 .msg spelling: comments and
// annotations dropped, `unsigned long` → uint32, `sequence<double, 32>` → float64[<=32], ...
std::vector<std::string> idl_fields(const std::string& idl, const std::string& name) {
  const std::size_t open = idl.find("{", idl.find("struct " + name + " "));
  std::istringstream body(idl.substr(open + 1, idl.find("};", open) - open - 1));
  const std::map<std::string, std::string> prim = {
      {"octet", "uint8"},          {"unsigned short", "uint16"},
      {"unsigned long", "uint32"}, {"unsigned long long", "uint64"},
      {"long long", "int64"},      {"double", "float64"}};
  std::vector<std::string> out;
  const std::regex field(R"(^\s*(?:@key\s+)?(.+?)\s+(\w+);)");
  const std::regex seq(R"(sequence<(\w+),\s*(\d+)>)"), str(R"(string<(\d+)>)");
  std::smatch m, t;
  for (std::string line; std::getline(body, line);) {
    if (!std::regex_search(line, m, field) || line.find("//") < line.find(';')) continue;
    const std::string type = m[1];
    std::string ros;
    if (std::regex_match(type, t, seq))
      ros = prim.at(t[1]) + "[<=" + t[2].str() + "]";
    else if (std::regex_match(type, t, str))
      ros = "string<=" + t[1].str();
    else
      ros = prim.at(type);
    out.push_back(ros + " " + m[2].str());
  }
  return out;
}

// "type name" per field of a .msg text.
std::vector<std::string> msg_fields(const std::string& msg) {
  std::istringstream in(msg);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) {
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string type, name;
    if (words >> type >> name) out.push_back(type + " " + name);
  }
  return out;
}

// The recordings' schemas (msg/teleop_msgs/*.msg, embedded) are the wire types of
// idl/teleop.idl field by field, so the CDR of encode_cdr, which follows the .msg files, is
// what DDS sends (docs/recording.md, "Schemas").
TEST(Ros2Types, MsgFilesMirrorTheIdlFieldByField) {
  std::ifstream in(std::string(TELEOP_SOURCE_DIR) + "/idl/teleop.idl");
  const std::string idl((std::istreambuf_iterator<char>(in)), {});
  for (const runtime::Ros2Type* t :
       {&runtime::kStateSampleType, &runtime::kChannelStatsType, &runtime::kProcessStatusType}) {
    const std::string name = std::string(t->name).substr(std::string(t->name).rfind('/') + 1);
    const std::vector<std::string> want = idl_fields(idl, name);
    EXPECT_GE(want.size(), 10u) << name;
    EXPECT_EQ(msg_fields(t->definition), want) << name;
  }
  const std::vector<std::string> state = idl_fields(idl, "StateSample");
  ASSERT_GE(state.size(), 2u);
  EXPECT_EQ(state[1], "uint16 wire_version");
  EXPECT_EQ(state.back(), "float64 energy");
}

// The boundary's schemas (docs/recording.md, "Device boundary"): the type's .msg, then each
// dependency after a line of 80 '=' and "MSG: pkg/Type", as ROS 2's recorders write them.
TEST(Ros2Types, BoundarySchemasConcatenateTheirDependencies) {
  auto file = [](const std::string& rel) {
    std::ifstream in(std::string(TELEOP_SOURCE_DIR) + "/msg/" + rel);
    return std::string((std::istreambuf_iterator<char>(in)), {});
  };
  const std::string rule = std::string(80, '=') + "\nMSG: ";
  const std::string joint = runtime::kJointStateType.definition;
  EXPECT_EQ(joint.rfind(file("sensor_msgs/msg/JointState.msg"), 0), 0u);
  EXPECT_NE(joint.find(rule + "std_msgs/Header\n" + file("std_msgs/msg/Header.msg")),
            std::string::npos);
  EXPECT_NE(
      joint.find(rule + "builtin_interfaces/Time\n" + file("builtin_interfaces/msg/Time.msg")),
      std::string::npos);
  const std::string wrench = runtime::kWrenchStampedType.definition;
  for (const char* dep : {"std_msgs/Header", "builtin_interfaces/Time", "geometry_msgs/Wrench",
                          "geometry_msgs/Vector3"})
    EXPECT_NE(wrench.find(rule + dep + "\n"), std::string::npos) << dep;
  EXPECT_NE(std::string(runtime::kOperatingStateType.definition).find(rule + "std_msgs/Header\n"),
            std::string::npos);
  EXPECT_STREQ(runtime::kWrenchStampedType.name, "geometry_msgs/msg/WrenchStamped");
}

// JointState, WrenchStamped and OperatingState in CDR field by field: header.stamp (sec
// rounded down, also before 1970), the received frame_id and joint names, the arrays as
// delivered; the largest JointState fits kMaxCdrBytes.
TEST(Recorder, BoundaryMessagesHaveTheRos2Layout) {
  std::uint8_t buf[runtime::kMaxCdrBytes];
  transport::DeviceJoints js;
  ASSERT_TRUE(transport::set_joint_names(js, 2, [](std::size_t i) {
    return std::string_view(i == 0 ? "shoulder_pan_joint" : "elbow");
  }));
  ASSERT_TRUE(transport::set_device_name(js.frame_id, "arm_base"));
  js.stamp_ns = -1;  // 1969: sec -1, nanosec 999999999
  js.n_position = js.n_velocity = 2;
  js.n_effort = transport::kMaxJoints;
  js.position = {{0.25, -1.5}};
  js.velocity = {{3.0, 4.0}};
  for (int i = 0; i < transport::kMaxJoints; ++i) js.effort[static_cast<std::size_t>(i)] = i;
  std::size_t n = runtime::encode_cdr(js, buf, sizeof buf);
  ASSERT_GT(n, 0u);
  mcap::CdrReader r(buf, n);
  EXPECT_EQ(static_cast<std::int32_t>(r.u32("sec")), -1);
  EXPECT_EQ(r.u32("nanosec"), 999'999'999u);
  std::string frame = "x";
  r.string(frame, 64, "frame_id");
  EXPECT_EQ(frame, "arm_base");
  ASSERT_EQ(r.u32("name"), 2u);
  std::string joint;
  r.string(joint, 64, "name[0]");
  EXPECT_EQ(joint, "shoulder_pan_joint");
  r.string(joint, 64, "name[1]");
  EXPECT_EQ(joint, "elbow");
  double v[transport::kMaxJoints];
  ASSERT_EQ(r.f64_sequence(v, transport::kMaxJoints, "position"), 2u);
  EXPECT_EQ(v[1], -1.5);
  ASSERT_EQ(r.f64_sequence(v, transport::kMaxJoints, "velocity"), 2u);
  EXPECT_EQ(v[0], 3.0);
  ASSERT_EQ(r.f64_sequence(v, transport::kMaxJoints, "effort"), 32u);
  EXPECT_EQ(v[31], 31.0);
  EXPECT_TRUE(r.done()) << r.error();

  transport::DeviceWrench w;
  w.stamp_ns = 1'700'000'000'123'456'789;
  w.force = {{1.0, 2.0, 3.0}};
  w.torque = {{4.0, 5.0, 6.0}};
  ASSERT_TRUE(transport::set_device_name(w.frame_id, "panda_link0"));
  n = runtime::encode_cdr(w, buf, sizeof buf);
  mcap::CdrReader rw(buf, n);
  EXPECT_EQ(rw.u32("sec"), 1'700'000'000u);
  EXPECT_EQ(rw.u32("nanosec"), 123'456'789u);
  rw.string(frame, 64, "frame_id");
  EXPECT_EQ(frame, "panda_link0");
  for (double want : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0}) EXPECT_EQ(rw.f64("wrench"), want);
  EXPECT_TRUE(rw.done()) << rw.error();

  transport::DeviceOperatingState op;
  op.stamp_ns = 2'000'000'000;
  op.state = transport::DeviceState::kEnabled;
  op.is_homed = true;
  n = runtime::encode_cdr(op, buf, sizeof buf);
  mcap::CdrReader ro(buf, n);
  EXPECT_EQ(ro.u32("sec"), 2u);
  EXPECT_EQ(ro.u32("nanosec"), 0u);
  ro.string(frame, 64, "frame_id");
  std::string state;
  ro.string(state, 16, "state");
  EXPECT_EQ(state, "ENABLED");
  EXPECT_EQ(ro.u8("is_homed"), 1u);
  EXPECT_EQ(ro.u8("is_busy"), 0u);
  EXPECT_TRUE(ro.done()) << ro.error();

  // The largest: 32 names and a frame_id of kMaxNameBytes, 32 entries in each array.
  transport::DeviceJoints big;
  const std::string longest(transport::kMaxNameBytes, 'j');
  ASSERT_TRUE(transport::set_joint_names(big, transport::kMaxJoints,
                                         [&](std::size_t) { return std::string_view(longest); }));
  ASSERT_TRUE(transport::set_device_name(big.frame_id, longest));
  big.n_position = big.n_velocity = big.n_effort = transport::kMaxJoints;
  EXPECT_EQ(runtime::encode_cdr(big, buf, sizeof buf), 3052u);
  EXPECT_LE(3052u, sizeof buf);
}

// Each pair's nine boundary topics, ROS 2 name and DDS topic, in the documented order.
TEST(Recorder, BoundaryTopicsOfEachPairAndSide) {
  const auto t = runtime::boundary_topics({0, 2}, "/teleop");
  ASSERT_EQ(t.size(), 18u);
  EXPECT_EQ(t[0].topic, "/teleop/pair0/leader/measured_js");
  EXPECT_EQ(t[0].dds_topic, "rt/teleop/pair0/leader/measured_js");
  EXPECT_EQ(t[3].topic, "/teleop/pair0/leader/joint_states");
  EXPECT_EQ(t[3].qos, transport::DeviceQos::kDefault);
  EXPECT_EQ(t[5].topic, "/teleop/pair0/follower/measured_cf");
  EXPECT_EQ(t[5].kind, runtime::BoundaryTopic::Kind::kWrench);
  EXPECT_EQ(t[7].qos, transport::DeviceQos::kLatched);  // follower operating_state
  EXPECT_EQ(t[17].topic, "/teleop/pair2/follower/joint_states");
}

// With a bus that has the boundary: the channels of the boundary topics that carried
// something are in the file (added with their first message), with publish_time the header
// stamp and log_time the receive time; a refused reader costs its topic only.
TEST(Recorder, BoundaryChannelsAreAddedWithTheirFirstMessage) {
  FakeDeviceBus device;
  FakeBus bus;
  bus.boundary = &device;
  runtime::RecorderOptions o = temp_recording("boundary");
  runtime::RecorderReport rep;
  {
    runtime::Recorder rec(bus, o);
    ASSERT_EQ(device.joints.size(), 6u);  // measured_js, servo_jf, joint_states per side
    ASSERT_EQ(device.wrench.size(), 1u);
    EXPECT_EQ(device.qos.at("rt/teleop/pair0/leader/joint_states"), transport::DeviceQos::kDefault);
    EXPECT_EQ(device.qos.at("rt/teleop/pair0/leader/measured_js"),
              transport::DeviceQos::kSensorData);
    transport::DeviceJoints js;
    js.n_position = js.n_velocity = js.n_effort = 2;
    for (int k = 0; k < 3; ++k) {
      js.stamp_ns = 5000 + k;
      js.t_receive_ns = 7000 + k;
      device.joints.at("rt/teleop/pair0/follower/measured_js")(js);
    }
    transport::DeviceWrench w;
    w.stamp_ns = 9000;
    w.t_receive_ns = 9500;
    device.wrench.at("rt/teleop/pair0/follower/measured_cf")(w);
    device.op.at("rt/teleop/pair0/follower/operating_state")(
        {42, transport::DeviceState::kEnabled});
    rec.stop();
    rep = rec.report();
  }
  ASSERT_TRUE(rep.error.empty()) << rep.error;
  std::map<std::string, runtime::RecordedChannel> by_topic;
  for (const runtime::RecordedChannel& c : rep.channels) by_topic[c.topic] = c;
  EXPECT_EQ(by_topic.at("/teleop/pair0/follower/measured_js").written, 3u);
  EXPECT_TRUE(by_topic.at("/teleop/pair0/follower/measured_js").boundary);
  EXPECT_NE(by_topic.at("/teleop/pair0/leader/operating_state").unavailable.find("not allowed"),
            std::string::npos);
  std::map<std::string, std::vector<std::pair<std::uint64_t, std::uint64_t>>> times;
  std::map<std::string, std::string> schema;
  const mcap::ReadResult r = mcap::read_mcap_file(o.out, [&](const mcap::MessageView& m) {
    times[m.channel_record->topic].emplace_back(m.log_time, m.publish_time);
    schema[m.channel_record->topic] = m.schema->name;
  });
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.channels.size(), 6u + 3u);  // the programs' six, and the three that carried
  EXPECT_EQ(times["/teleop/pair0/follower/measured_js"],
            (std::vector<std::pair<std::uint64_t, std::uint64_t>>{
                {7000, 5000}, {7001, 5001}, {7002, 5002}}));
  EXPECT_EQ(times["/teleop/pair0/follower/measured_cf"],
            (std::vector<std::pair<std::uint64_t, std::uint64_t>>{{9500, 9000}}));
  EXPECT_EQ(times["/teleop/pair0/follower/operating_state"].at(0).second, 42u);
  EXPECT_EQ(schema["/teleop/pair0/follower/measured_cf"], "geometry_msgs/msg/WrenchStamped");
  EXPECT_EQ(schema["/teleop/pair0/follower/operating_state"], "crtk_msgs/msg/OperatingState");
  fs::remove(o.out);
}

}  // namespace
