// The device boundary on Cyclone DDS (docs/devices.md): ROS 2's wire types, generated from
// msg/ (common/ros2_msgs.cmake), on "rt/..." topics without partitions, with the QoS of
// docs/devices.md "QoS". The only translation unit that sees those generated C types.

#include "dds_device_bus.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "crtk_msgs/msg/OperatingState_.h"
#include "dds_listener.hpp"
#include "dds_raii.hpp"
#include "geometry_msgs/msg/WrenchStamped_.h"
#include "sensor_msgs/msg/JointState_.h"

namespace teleop::transport::detail {
namespace {

using JointStateMsg = sensor_msgs_msg_dds__JointState_;
using WrenchMsg = geometry_msgs_msg_dds__WrenchStamped_;
using OperatingStateMsg = crtk_msgs_msg_dds__OperatingState_;

// Samples taken per dds_take (loaned: Cyclone deserializes the strings and unbounded
// sequences into buffers of its own, returned with the loan).
constexpr std::uint32_t kTakeBatch = 8;
// ROS 2's rmw_qos_profile_sensor_data: KEEP_LAST 5; its default profile: KEEP_LAST 10.
constexpr std::int32_t kSensorDepth = 5;
constexpr std::int32_t kDefaultDepth = 10;

// docs/devices.md, "QoS": the ROS 2 profile of each kind of boundary topic.
Qos device_qos(DeviceQos kind) {
  Qos q = make_qos();
  switch (kind) {
    case DeviceQos::kSensorData:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, DDS_MSECS(0));
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kSensorDepth);
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      break;
    case DeviceQos::kDefault:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, kDefaultDepth);
      dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
      break;
    case DeviceQos::kLatched:
      dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
  }
  return q;
}

// builtin_interfaces/Time from CLOCK_REALTIME ns, and back (sec rounded down).
void set_stamp(builtin_interfaces_msg_dds__Time_& t, std::int64_t ns) noexcept {
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t rem = ns % 1'000'000'000;
  if (rem < 0) {
    rem += 1'000'000'000;
    --sec;
  }
  t.sec = static_cast<std::int32_t>(sec);
  t.nanosec = static_cast<std::uint32_t>(rem);
}
std::int64_t stamp_ns(const builtin_interfaces_msg_dds__Time_& t) noexcept {
  return static_cast<std::int64_t>(t.sec) * 1'000'000'000 + t.nanosec;
}

// dds_write only reads the sample, so its buffers may borrow const data (_release false:
// never freed by Cyclone).
char* borrow(const char* s) noexcept { return const_cast<char*>(s); }
void borrow(dds_sequence_double& seq, const double* data, int n) noexcept {
  const auto len = static_cast<std::uint32_t>(std::clamp(n, 0, kMaxJoints));
  seq._buffer = const_cast<double*>(data);
  seq._maximum = len;
  seq._length = len;
  seq._release = false;
}

// A received string (Cyclone never hands over a null one; "" if it did).
std::string_view str(const char* s) noexcept { return s != nullptr ? s : ""; }

bool copy_seq(const dds_sequence_double& seq, double* dst, int& n) noexcept {
  if (seq._length > static_cast<std::uint32_t>(kMaxJoints)) return false;
  std::copy(seq._buffer, seq._buffer + seq._length, dst);
  n = static_cast<int>(seq._length);
  return true;
}

int matched_writers(dds_entity_t writer) {
  dds_publication_matched_status_t st{};
  if (dds_get_publication_matched_status(writer, &st) != DDS_RETCODE_OK) return 0;
  return static_cast<int>(st.current_count);
}

class DdsJointsWriter final : public JointsWriter {
 public:
  DdsJointsWriter(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                  const std::string& name, const std::vector<std::string>& names)
      : names_(names),
        writer_(check_entity(dds_create_writer(participant, topic, qos, nullptr),
                             ("writer on " + name).c_str())) {
    if (names_.size() > static_cast<std::size_t>(kMaxJoints))
      throw DdsError("DDS: more than " + std::to_string(kMaxJoints) + " joint names for " + name);
    for (const std::string& n : names_) name_ptrs_.push_back(borrow(n.c_str()));
  }
  bool publish(const DeviceJoints& s) noexcept override {
    JointStateMsg m{};
    set_stamp(m.header.stamp, s.stamp_ns);
    m.header.frame_id = borrow("");
    m.name._buffer = name_ptrs_.data();
    m.name._length = m.name._maximum = static_cast<std::uint32_t>(name_ptrs_.size());
    m.name._release = false;
    borrow(m.position, s.position.data(), s.n_position);
    borrow(m.velocity, s.velocity.data(), s.n_velocity);
    borrow(m.effort, s.effort.data(), s.n_effort);
    return dds_write(writer_.get(), &m) == DDS_RETCODE_OK;
  }
  int matched() const override { return matched_writers(writer_.get()); }

 private:
  std::vector<std::string> names_;
  std::vector<char*> name_ptrs_;  // into names_, set once
  Entity writer_;
};

class DdsWrenchWriter final : public WrenchWriter {
 public:
  DdsWrenchWriter(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                  const std::string& name, const std::string& frame_id)
      : frame_id_(frame_id),
        writer_(check_entity(dds_create_writer(participant, topic, qos, nullptr),
                             ("writer on " + name).c_str())) {}
  bool publish(const DeviceWrench& s) noexcept override {
    WrenchMsg m{};
    set_stamp(m.header.stamp, s.stamp_ns);
    m.header.frame_id = borrow(frame_id_.c_str());
    m.wrench.force = {s.force[0], s.force[1], s.force[2]};
    m.wrench.torque = {s.torque[0], s.torque[1], s.torque[2]};
    return dds_write(writer_.get(), &m) == DDS_RETCODE_OK;
  }
  int matched() const override { return matched_writers(writer_.get()); }

 private:
  std::string frame_id_;
  Entity writer_;
};

class DdsOperatingStateWriter final : public OperatingStateWriter {
 public:
  DdsOperatingStateWriter(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                          const std::string& name)
      : writer_(check_entity(dds_create_writer(participant, topic, qos, nullptr),
                             ("writer on " + name).c_str())) {}
  bool publish(const DeviceOperatingState& s) noexcept override {
    OperatingStateMsg m{};
    set_stamp(m.header.stamp, s.stamp_ns);
    m.header.frame_id = borrow("");
    m.state = borrow(device_state_name(s.state));
    m.is_homed = s.is_homed;
    m.is_busy = s.is_busy;
    return dds_write(writer_.get(), &m) == DDS_RETCODE_OK;
  }

 private:
  Entity writer_;
};

// A boundary reader: takes loaned samples on Cyclone's delivery thread and hands each valid
// one to Derived::deliver(msg, publication handle, receive time).
template <class Derived, class Msg>
class DeviceReader : public ListenerReader<DeviceReader<Derived, Msg>> {
 public:
  ~DeviceReader() override { this->delete_reader(); }
  std::uint64_t malformed() const noexcept override {
    return malformed_.load(std::memory_order_relaxed);
  }
  void drain(dds_entity_t rd) noexcept {
    for (;;) {
      std::array<void*, kTakeBatch> buf{};
      std::array<dds_sample_info_t, kTakeBatch> infos{};
      const dds_return_t n = dds_take(rd, buf.data(), infos.data(), kTakeBatch, kTakeBatch);
      if (n <= 0) return;
      const std::int64_t now = realtime_now_ns();
      for (dds_return_t i = 0; i < n; ++i) {
        const dds_sample_info_t& info = infos[static_cast<std::size_t>(i)];
        if (!info.valid_data) continue;
        if (!static_cast<Derived*>(this)->deliver(
                *static_cast<const Msg*>(buf[static_cast<std::size_t>(i)]), info.publication_handle,
                now))
          malformed_.fetch_add(1, std::memory_order_relaxed);
      }
      (void)dds_return_loan(rd, buf.data(), n);
      if (static_cast<std::uint32_t>(n) < kTakeBatch) return;
    }
  }

 protected:
  std::atomic<std::uint64_t> malformed_{0};
};

class DdsJointsReader final : public DeviceReader<DdsJointsReader, JointStateMsg> {
 public:
  DdsJointsReader(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                  const std::string& name, const std::vector<std::string>& names, JointsHandler h)
      : names_(names), handler_(std::move(h)) {
    create(participant, topic, qos, name);  // last: the listener may fire at once
  }
  ~DdsJointsReader() override { delete_reader(); }
  // False (dropped, counted) for an array over kMaxJoints or a name over kMaxNameBytes.
  bool deliver(const JointStateMsg& m, dds_instance_handle_t writer, std::int64_t now) noexcept {
    if (!set_joint_names(s_, m.name._length,
                         [&m](std::size_t i) { return str(m.name._buffer[i]); }) ||
        !set_device_name(s_.frame_id, str(m.header.frame_id)))
      return false;
    if (!copy_seq(m.position, s_.position.data(), s_.n_position) ||
        !copy_seq(m.velocity, s_.velocity.data(), s_.n_velocity) ||
        !copy_seq(m.effort, s_.effort.data(), s_.n_effort))
      return false;
    s_.stamp_ns = stamp_ns(m.header.stamp);
    s_.names_match = names_match();
    s_.t_receive_ns = now;
    s_.writer = writer;
    handler_(s_);
    return true;
  }

 private:
  // On the names just copied into s_.
  bool names_match() const noexcept {
    if (s_.n_name == 0) return true;
    if (static_cast<std::size_t>(s_.n_name) != names_.size()) return false;
    for (std::size_t i = 0; i < names_.size(); ++i)
      if (names_[i] != device_name(s_.name[i])) return false;
    return true;
  }
  std::vector<std::string> names_;
  JointsHandler handler_;
  DeviceJoints s_;
};

class DdsWrenchReader final : public DeviceReader<DdsWrenchReader, WrenchMsg> {
 public:
  DdsWrenchReader(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                  const std::string& name, WrenchHandler h)
      : handler_(std::move(h)) {
    create(participant, topic, qos, name);
  }
  ~DdsWrenchReader() override { delete_reader(); }
  // False (dropped, counted) for a frame_id over kMaxNameBytes.
  bool deliver(const WrenchMsg& m, dds_instance_handle_t writer, std::int64_t now) noexcept {
    DeviceWrench w;
    if (!set_device_name(w.frame_id, str(m.header.frame_id))) return false;
    w.stamp_ns = stamp_ns(m.header.stamp);
    w.force = {m.wrench.force.x, m.wrench.force.y, m.wrench.force.z};
    w.torque = {m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z};
    w.t_receive_ns = now;
    w.writer = writer;
    handler_(w);
    return true;
  }

 private:
  WrenchHandler handler_;
};

class DdsOperatingStateReader final
    : public DeviceReader<DdsOperatingStateReader, OperatingStateMsg> {
 public:
  DdsOperatingStateReader(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                          const std::string& name, OperatingStateHandler h)
      : handler_(std::move(h)) {
    create(participant, topic, qos, name);
  }
  ~DdsOperatingStateReader() override { delete_reader(); }
  // An unknown state string is malformed.
  bool deliver(const OperatingStateMsg& m, dds_instance_handle_t, std::int64_t) noexcept {
    DeviceOperatingState s;
    if (!device_state_from_name(m.state, s.state)) return false;
    s.stamp_ns = stamp_ns(m.header.stamp);
    s.is_homed = m.is_homed;
    s.is_busy = m.is_busy;
    handler_(s);
    return true;
  }

 private:
  OperatingStateHandler handler_;
};

class DdsDeviceBus final : public DeviceBus {
 public:
  explicit DdsDeviceBus(dds_entity_t participant) : participant_(participant) {}

  std::unique_ptr<JointsWriter> joints_writer(const std::string& name,
                                              const std::vector<std::string>& names,
                                              DeviceQos qos) override {
    check_device_names(names, name);
    const Qos q = device_qos(qos);
    return std::make_unique<DdsJointsWriter>(
        participant_, topic(name, &sensor_msgs_msg_dds__JointState__desc), q.get(), name, names);
  }
  std::unique_ptr<Subscription> joints_reader(const std::string& name,
                                              const std::vector<std::string>& names, DeviceQos qos,
                                              JointsHandler h) override {
    if (!h) throw DdsError("DDS: joints_reader on " + name + " needs a handler");
    check_device_names(names, name);
    const Qos q = device_qos(qos);
    return std::make_unique<DdsJointsReader>(participant_,
                                             topic(name, &sensor_msgs_msg_dds__JointState__desc),
                                             q.get(), name, names, std::move(h));
  }
  std::unique_ptr<WrenchWriter> wrench_writer(const std::string& name,
                                              const std::string& frame_id) override {
    check_device_name(frame_id, name, true);
    const Qos q = device_qos(DeviceQos::kSensorData);
    return std::make_unique<DdsWrenchWriter>(
        participant_, topic(name, &geometry_msgs_msg_dds__WrenchStamped__desc), q.get(), name,
        frame_id);
  }
  std::unique_ptr<Subscription> wrench_reader(const std::string& name, WrenchHandler h) override {
    if (!h) throw DdsError("DDS: wrench_reader on " + name + " needs a handler");
    const Qos q = device_qos(DeviceQos::kSensorData);
    return std::make_unique<DdsWrenchReader>(
        participant_, topic(name, &geometry_msgs_msg_dds__WrenchStamped__desc), q.get(), name,
        std::move(h));
  }
  std::unique_ptr<OperatingStateWriter> operating_state_writer(const std::string& name) override {
    const Qos q = device_qos(DeviceQos::kLatched);
    return std::make_unique<DdsOperatingStateWriter>(
        participant_, topic(name, &crtk_msgs_msg_dds__OperatingState__desc), q.get(), name);
  }
  std::unique_ptr<Subscription> operating_state_reader(const std::string& name,
                                                       OperatingStateHandler h) override {
    if (!h) throw DdsError("DDS: operating_state_reader on " + name + " needs a handler");
    const Qos q = device_qos(DeviceQos::kLatched);
    return std::make_unique<DdsOperatingStateReader>(
        participant_, topic(name, &crtk_msgs_msg_dds__OperatingState__desc), q.get(), name,
        std::move(h));
  }

 private:
  // One topic entity per name (owned by the participant); a name used with two types is
  // refused by Cyclone.
  dds_entity_t topic(const std::string& name, const dds_topic_descriptor_t* desc) {
    if (name.empty()) throw DdsError("DDS: empty topic name");
    const auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    const dds_entity_t t =
        check_entity(dds_create_topic(participant_, desc, name.c_str(), nullptr, nullptr),
                     ("topic " + name).c_str());
    topics_.emplace(name, t);
    return t;
  }
  dds_entity_t participant_;
  std::map<std::string, dds_entity_t> topics_;
};

}  // namespace

std::unique_ptr<DeviceBus> make_dds_device_bus(dds_entity_t participant) {
  return std::make_unique<DdsDeviceBus>(participant);
}

}  // namespace teleop::transport::detail
