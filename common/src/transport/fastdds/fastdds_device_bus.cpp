// The device boundary on Fast DDS 2.9 (docs/devices.md): the types fastddsgen -typeros2
// generated from msg/ (common/ros2_msgs.cmake), registered as ROS 2 names them on the wire
// (sensor_msgs::msg::dds_::JointState_), on "rt/..." topics without partitions, with the QoS
// of docs/devices.md "QoS", as dds_device_bus.cpp does on Cyclone. Every QoS is set in full
// and data sharing is off, XCDR1, as in fastdds_bus.cpp.

#include "fastdds_device_bus.hpp"

#include <algorithm>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <map>

#include "crtk_msgs/msg/OperatingStatePubSubTypes.h"
#include "fastdds_reader.hpp"
#include "geometry_msgs/msg/WrenchStampedPubSubTypes.h"
#include "sensor_msgs/msg/JointStatePubSubTypes.h"

namespace teleop::transport::fastdds_detail {
namespace {

constexpr const char* kJointStateType = "sensor_msgs::msg::dds_::JointState_";
constexpr const char* kWrenchType = "geometry_msgs::msg::dds_::WrenchStamped_";
constexpr const char* kOperatingStateType = "crtk_msgs::msg::dds_::OperatingState_";
// ROS 2's rmw_qos_profile_sensor_data: KEEP_LAST 5; its default profile: KEEP_LAST 10.
constexpr std::int32_t kSensorDepth = 5;
constexpr std::int32_t kDefaultDepth = 10;

// docs/devices.md, "QoS", for a writer or a reader (keyless topics: one instance).
template <class Qos>
void set_device_qos(Qos& q, DeviceQos kind) {
  const bool reliable = kind != DeviceQos::kSensorData;
  const std::int32_t depth = kind == DeviceQos::kSensorData ? kSensorDepth
                             : kind == DeviceQos::kDefault  ? kDefaultDepth
                                                            : 1;
  q.reliability().kind =
      reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 100'000'000);
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.durability().kind = kind == DeviceQos::kLatched ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                    : dds::VOLATILE_DURABILITY_QOS;
  q.resource_limits().max_samples_per_instance = depth;
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples = depth;
  q.resource_limits().allocated_samples = depth;
  q.data_sharing().off();
  q.endpoint().history_memory_policy =
      eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
}

dds::DataWriterQos device_writer_qos(DeviceQos kind) {
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  set_device_qos(q, kind);
  q.publish_mode().kind = dds::SYNCHRONOUS_PUBLISH_MODE;
  q.representation().m_value.clear();
  q.representation().m_value.push_back(dds::XCDR_DATA_REPRESENTATION);
  return q;
}

dds::DataReaderQos device_reader_qos(DeviceQos kind) {
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  set_device_qos(q, kind);
  q.type_consistency().representation.m_value.clear();
  q.type_consistency().representation.m_value.push_back(dds::XCDR_DATA_REPRESENTATION);
  return q;
}

void set_stamp(builtin_interfaces::msg::Time& t, std::int64_t ns) noexcept {
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t rem = ns % 1'000'000'000;
  if (rem < 0) {
    rem += 1'000'000'000;
    --sec;
  }
  t.sec(static_cast<std::int32_t>(sec));
  t.nanosec(static_cast<std::uint32_t>(rem));
}
std::int64_t stamp_ns(const builtin_interfaces::msg::Time& t) noexcept {
  return static_cast<std::int64_t>(t.sec()) * 1'000'000'000 + t.nanosec();
}

// The publication handle (the writer's GUID) folded to 64 bits, never 0 (FNV-1a).
std::uint64_t writer_id(const dds::SampleInfo& info) noexcept {
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < 16; ++i) {
    h ^= static_cast<std::uint8_t>(info.publication_handle.value[i]);
    h *= 1099511628211ull;
  }
  return h == 0 ? 1 : h;
}

void assign(std::vector<double>& v, const std::array<double, kMaxJoints>& a, int n) noexcept {
  const auto len = static_cast<std::ptrdiff_t>(std::clamp(n, 0, kMaxJoints));
  v.assign(a.begin(), a.begin() + len);  // within the reserved capacity
}

// The names were set when the writer was made; the arrays are refilled within their reserved
// capacity: no allocation.
void fill_joints(const DeviceJoints& s, sensor_msgs::msg::JointState& m) {
  set_stamp(m.header().stamp(), s.stamp_ns);
  assign(m.position(), s.position, s.n_position);
  assign(m.velocity(), s.velocity, s.n_velocity);
  assign(m.effort(), s.effort, s.n_effort);
}

class FastJointsWriter final : public JointsWriter {
 public:
  FastJointsWriter(dds::Publisher* pub, dds::Topic* topic, DeviceQos qos, const std::string& name,
                   const std::vector<std::string>& names)
      : w_(pub, topic, device_writer_qos(qos), name) {
    if (names.size() > static_cast<std::size_t>(kMaxJoints))
      throw DdsError("Fast DDS: more than " + std::to_string(kMaxJoints) + " joint names for " +
                     name);
    w_.msg().name(names);
    w_.msg().position().reserve(kMaxJoints);
    w_.msg().velocity().reserve(kMaxJoints);
    w_.msg().effort().reserve(kMaxJoints);
  }
  bool publish(const DeviceJoints& s) noexcept override { return w_.write(s); }
  int matched() const override { return w_.matched(); }

 private:
  FastWriter<sensor_msgs::msg::JointState, DeviceJoints, &fill_joints> w_;
};

void fill_wrench(const DeviceWrench& s, geometry_msgs::msg::WrenchStamped& m) {
  set_stamp(m.header().stamp(), s.stamp_ns);
  m.wrench().force().x(s.force[0]);
  m.wrench().force().y(s.force[1]);
  m.wrench().force().z(s.force[2]);
  m.wrench().torque().x(s.torque[0]);
  m.wrench().torque().y(s.torque[1]);
  m.wrench().torque().z(s.torque[2]);
}

class FastWrenchWriter final : public WrenchWriter {
 public:
  FastWrenchWriter(dds::Publisher* pub, dds::Topic* topic, const std::string& name,
                   const std::string& frame_id)
      : w_(pub, topic, device_writer_qos(DeviceQos::kSensorData), name) {
    w_.msg().header().frame_id(frame_id);
  }
  bool publish(const DeviceWrench& s) noexcept override { return w_.write(s); }
  int matched() const override { return w_.matched(); }

 private:
  FastWriter<geometry_msgs::msg::WrenchStamped, DeviceWrench, &fill_wrench> w_;
};

void fill_operating_state(const DeviceOperatingState& s, crtk_msgs::msg::OperatingState& m) {
  set_stamp(m.header().stamp(), s.stamp_ns);
  m.state().assign(device_state_name(s.state));
  m.is_homed(s.is_homed);
  m.is_busy(s.is_busy);
}

class FastOperatingStateWriter final : public OperatingStateWriter {
 public:
  FastOperatingStateWriter(dds::Publisher* pub, dds::Topic* topic, const std::string& name)
      : w_(pub, topic, device_writer_qos(DeviceQos::kLatched), name) {
    w_.msg().state().reserve(16);  // the longest CRTK state name fits: assign allocates nothing
  }
  bool publish(const DeviceOperatingState& s) noexcept override { return w_.write(s); }

 private:
  FastWriter<crtk_msgs::msg::OperatingState, DeviceOperatingState, &fill_operating_state> w_;
};

// Copies a sequence into a DeviceJoints array; false over kMaxJoints.
bool copy_seq(const std::vector<double>& v, std::array<double, kMaxJoints>& dst, int& n) noexcept {
  if (v.size() > static_cast<std::size_t>(kMaxJoints)) return false;
  std::copy(v.begin(), v.end(), dst.begin());
  n = static_cast<int>(v.size());
  return true;
}

class FastJointsReader final : public FastReader<FastJointsReader> {
 public:
  FastJointsReader(dds::Subscriber* sub, dds::Topic* topic, DeviceQos qos, const std::string& name,
                   const std::vector<std::string>& names, JointsHandler h)
      : names_(names), handler_(std::move(h)) {
    msg_.name().reserve(kMaxJoints + 1);
    msg_.position().reserve(kMaxJoints + 1);
    msg_.velocity().reserve(kMaxJoints + 1);
    msg_.effort().reserve(kMaxJoints + 1);
    create(sub, topic, device_reader_qos(qos), name);  // last: the listener may fire at once
  }
  ~FastJointsReader() override { delete_reader(); }
  ReturnCode_t next(dds::DataReader* r, dds::SampleInfo& info) {
    return r->take_next_sample(&msg_, &info);
  }
  void deliver(const dds::SampleInfo& info) noexcept {
    const auto& names = msg_.name();
    if (!set_joint_names(s_, names.size(),
                         [&names](std::size_t i) { return std::string_view(names[i]); }) ||
        !set_device_name(s_.frame_id, msg_.header().frame_id()) ||
        !copy_seq(msg_.position(), s_.position, s_.n_position) ||
        !copy_seq(msg_.velocity(), s_.velocity, s_.n_velocity) ||
        !copy_seq(msg_.effort(), s_.effort, s_.n_effort)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    s_.stamp_ns = stamp_ns(msg_.header().stamp());
    s_.names_match = names.empty() || names == names_;
    s_.t_receive_ns = realtime_now_ns();
    s_.writer = writer_id(info);
    handler_(s_);
  }

 private:
  sensor_msgs::msg::JointState msg_;
  std::vector<std::string> names_;
  JointsHandler handler_;
  DeviceJoints s_;
};

class FastWrenchReader final : public FastReader<FastWrenchReader> {
 public:
  FastWrenchReader(dds::Subscriber* sub, dds::Topic* topic, const std::string& name,
                   WrenchHandler h)
      : handler_(std::move(h)) {
    create(sub, topic, device_reader_qos(DeviceQos::kSensorData), name);
  }
  ~FastWrenchReader() override { delete_reader(); }
  ReturnCode_t next(dds::DataReader* r, dds::SampleInfo& info) {
    return r->take_next_sample(&msg_, &info);
  }
  void deliver(const dds::SampleInfo& info) noexcept {
    const auto& f = msg_.wrench().force();
    const auto& t = msg_.wrench().torque();
    DeviceWrench w;
    if (!set_device_name(w.frame_id, msg_.header().frame_id())) {  // over kMaxNameBytes
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    w.stamp_ns = stamp_ns(msg_.header().stamp());
    w.force = {f.x(), f.y(), f.z()};
    w.torque = {t.x(), t.y(), t.z()};
    w.t_receive_ns = realtime_now_ns();
    w.writer = writer_id(info);
    handler_(w);
  }

 private:
  geometry_msgs::msg::WrenchStamped msg_;
  WrenchHandler handler_;
};

class FastOperatingStateReader final : public FastReader<FastOperatingStateReader> {
 public:
  FastOperatingStateReader(dds::Subscriber* sub, dds::Topic* topic, const std::string& name,
                           OperatingStateHandler h)
      : handler_(std::move(h)) {
    create(sub, topic, device_reader_qos(DeviceQos::kLatched), name);
  }
  ~FastOperatingStateReader() override { delete_reader(); }
  ReturnCode_t next(dds::DataReader* r, dds::SampleInfo& info) {
    return r->take_next_sample(&msg_, &info);
  }
  // An unknown state string is malformed.
  void deliver(const dds::SampleInfo&) noexcept {
    DeviceOperatingState s;
    if (!device_state_from_name(msg_.state().c_str(), s.state)) {
      malformed_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    s.stamp_ns = stamp_ns(msg_.header().stamp());
    s.is_homed = msg_.is_homed();
    s.is_busy = msg_.is_busy();
    handler_(s);
  }

 private:
  crtk_msgs::msg::OperatingState msg_;
  OperatingStateHandler handler_;
};

class FastDeviceBus final : public DeviceBus {
 public:
  explicit FastDeviceBus(dds::DomainParticipant* p) : participant_(p) {
    register_type(new sensor_msgs::msg::JointStatePubSubType());
    register_type(new geometry_msgs::msg::WrenchStampedPubSubType());
    register_type(new crtk_msgs::msg::OperatingStatePubSubType());
  }
  ~FastDeviceBus() override {
    // The readers and writers made here are gone (they must not outlive the bus).
    if (publisher_ != nullptr) participant_->delete_publisher(publisher_);
    if (subscriber_ != nullptr) participant_->delete_subscriber(subscriber_);
    for (auto& t : topics_) participant_->delete_topic(t.second);
  }

  std::unique_ptr<JointsWriter> joints_writer(const std::string& name,
                                              const std::vector<std::string>& names,
                                              DeviceQos qos) override {
    check_device_names(names, name);
    return std::make_unique<FastJointsWriter>(publisher(), topic(name, kJointStateType), qos, name,
                                              names);
  }
  std::unique_ptr<Subscription> joints_reader(const std::string& name,
                                              const std::vector<std::string>& names, DeviceQos qos,
                                              JointsHandler h) override {
    if (!h) throw DdsError("Fast DDS: joints_reader on " + name + " needs a handler");
    check_device_names(names, name);
    return std::make_unique<FastJointsReader>(subscriber(), topic(name, kJointStateType), qos, name,
                                              names, std::move(h));
  }
  std::unique_ptr<WrenchWriter> wrench_writer(const std::string& name,
                                              const std::string& frame_id) override {
    check_device_name(frame_id, name, true);
    return std::make_unique<FastWrenchWriter>(publisher(), topic(name, kWrenchType), name,
                                              frame_id);
  }
  std::unique_ptr<Subscription> wrench_reader(const std::string& name, WrenchHandler h) override {
    if (!h) throw DdsError("Fast DDS: wrench_reader on " + name + " needs a handler");
    return std::make_unique<FastWrenchReader>(subscriber(), topic(name, kWrenchType), name,
                                              std::move(h));
  }
  std::unique_ptr<OperatingStateWriter> operating_state_writer(const std::string& name) override {
    return std::make_unique<FastOperatingStateWriter>(publisher(), topic(name, kOperatingStateType),
                                                      name);
  }
  std::unique_ptr<Subscription> operating_state_reader(const std::string& name,
                                                       OperatingStateHandler h) override {
    if (!h) throw DdsError("Fast DDS: operating_state_reader on " + name + " needs a handler");
    return std::make_unique<FastOperatingStateReader>(
        subscriber(), topic(name, kOperatingStateType), name, std::move(h));
  }

 private:
  void register_type(dds::TopicDataType* t) {
    dds::TypeSupport ts(t);
    if (ts.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw DdsError("Fast DDS: cannot register type " + ts.get_type_name());
  }
  dds::Topic* topic(const std::string& name, const char* type) {
    if (name.empty()) throw DdsError("Fast DDS: empty topic name");
    const auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    dds::Topic* t = participant_->create_topic(name, type, dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw DdsError("Fast DDS: cannot create topic " + name + " of " + type);
    topics_.emplace(name, t);
    return t;
  }
  // The default partition: no partitions on rt/ topics (docs/devices.md, "Topics").
  dds::Publisher* publisher() {
    if (publisher_ == nullptr)
      publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    if (publisher_ == nullptr) throw DdsError("Fast DDS: cannot create the boundary's publisher");
    return publisher_;
  }
  dds::Subscriber* subscriber() {
    if (subscriber_ == nullptr)
      subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (subscriber_ == nullptr) throw DdsError("Fast DDS: cannot create the boundary's subscriber");
    return subscriber_;
  }

  dds::DomainParticipant* participant_;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, dds::Topic*> topics_;
};

}  // namespace

std::unique_ptr<DeviceBus> make_fastdds_device_bus(dds::DomainParticipant* p) {
  return std::make_unique<FastDeviceBus>(p);
}

}  // namespace teleop::transport::fastdds_detail
