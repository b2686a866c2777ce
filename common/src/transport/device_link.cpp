#include "teleop/transport/device_link.hpp"

#include <atomic>
#include <cstring>
#include <thread>

#include "teleop/transport/dds_error.hpp"
#include "teleop/util/spsc_ring.hpp"

namespace teleop::transport {

std::string device_topic(const std::string& ns, std::uint32_t pair, const std::string& side,
                         const char* leaf) {
  std::string name = ns;
  while (!name.empty() && name.back() == '/') name.pop_back();
  if (!name.empty() && name.front() != '/') name.insert(name.begin(), '/');
  return name + "/pair" + std::to_string(pair) + "/" + side + "/" + leaf;
}

std::string ros_to_dds_topic(const std::string& ros_name) {
  return ros_name.empty() || ros_name.front() != '/' ? "rt/" + ros_name : "rt" + ros_name;
}

const char* device_state_name(DeviceState s) noexcept {
  switch (s) {
    case DeviceState::kDisabled:
      return "DISABLED";
    case DeviceState::kEnabled:
      return "ENABLED";
    case DeviceState::kPaused:
      return "PAUSED";
    case DeviceState::kFault:
      return "FAULT";
  }
  return "FAULT";
}

bool device_state_from_name(const char* name, DeviceState& out) noexcept {
  if (name == nullptr) return false;
  for (DeviceState s :
       {DeviceState::kDisabled, DeviceState::kEnabled, DeviceState::kPaused, DeviceState::kFault})
    if (std::strcmp(name, device_state_name(s)) == 0) {
      out = s;
      return true;
    }
  return false;
}

bool set_device_name(DeviceName& out, std::string_view s) noexcept {
  if (s.size() > kMaxNameBytes) return false;
  std::memcpy(out.data(), s.data(), s.size());
  out[s.size()] = '\0';
  return true;
}

std::string_view device_name(const DeviceName& n) noexcept {
  return std::string_view(n.data(), ::strnlen(n.data(), kMaxNameBytes));
}

void check_device_name(const std::string& s, const std::string& dds_topic, bool frame) {
  if (s.size() > kMaxNameBytes)
    throw DdsError(std::string(frame ? "frame_id '" : "joint name '") + s + "' on " + dds_topic +
                   " is longer than " + std::to_string(kMaxNameBytes) +
                   " bytes (docs/devices.md, \"Types\")");
}

void check_device_names(const std::vector<std::string>& names, const std::string& dds_topic) {
  for (const std::string& n : names) check_device_name(n, dds_topic);
}

DeviceBus& device_bus(Bus& bus) {
  DeviceBus* d = bus.device();
  if (d == nullptr)
    throw DdsError("this transport has no device boundary topics (docs/devices.md)");
  return *d;
}

}  // namespace teleop::transport

namespace teleop::transport {
namespace {

// The mailboxes between a receive thread (the only producer) and the tick (the only consumer):
// full, a new sample is dropped and counted.
template <class T>
class Mailbox {
 public:
  explicit Mailbox(int depth) : ring_(static_cast<std::size_t>(depth)) {}
  void push(const T& s) noexcept {
    if (!ring_.try_push(s)) overflowed_.fetch_add(1, std::memory_order_relaxed);
  }
  bool take(T& out) noexcept { return ring_.try_pop(out); }
  std::uint64_t overflowed() const noexcept { return overflowed_.load(std::memory_order_relaxed); }

 private:
  util::SpscRing<T> ring_;
  std::atomic<std::uint64_t> overflowed_{0};
};

// The DDS topic of one leaf of a side's boundary.
std::string leaf_topic(const DeviceEndpoint& w, const char* leaf) {
  return ros_to_dds_topic(device_topic(w.ros_namespace, w.pair, w.side, leaf));
}

void check_endpoint(const DeviceEndpoint& w) {
  if (w.side != "leader" && w.side != "follower")
    throw DdsError("device boundary: side must be \"leader\" or \"follower\", got \"" + w.side +
                   "\"");
  if (w.depth < 1)
    throw DdsError("device boundary: depth must be >= 1, got " + std::to_string(w.depth));
  if (w.joint_names.size() > static_cast<std::size_t>(kMaxJoints))
    throw DdsError("device boundary: more than " + std::to_string(kMaxJoints) + " joint names");
}

// Until ready() or timeout, polling at 10 ms (set-up only).
template <class Ready>
bool wait_until(std::chrono::milliseconds timeout, Ready ready) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (ready()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

class BusDeviceClientLink final : public DeviceClientLink {
 public:
  BusDeviceClientLink(std::shared_ptr<Bus> bus, const DeviceEndpoint& w)
      : bus_(std::move(bus)), states_(w.depth), wrenches_(w.depth) {
    DeviceBus& d = device_bus(*bus_);
    command_ = d.joints_writer(leaf_topic(w, kServoJf), w.joint_names, DeviceQos::kSensorData);
    state_ = d.joints_reader(leaf_topic(w, kMeasuredJs), w.joint_names, DeviceQos::kSensorData,
                             [this](const DeviceJoints& s) { states_.push(s); });
    if (w.side == "follower")
      wrench_ = d.wrench_reader(leaf_topic(w, kMeasuredCf),
                                [this](const DeviceWrench& s) { wrenches_.push(s); });
  }
  ~BusDeviceClientLink() override {
    state_.reset();  // no handler call after these
    wrench_.reset();
    command_.reset();
  }
  bool take_state(DeviceJoints& out) noexcept override { return states_.take(out); }
  bool take_wrench(DeviceWrench& out) noexcept override { return wrenches_.take(out); }
  bool send_command(const DeviceJoints& cmd) noexcept override { return command_->publish(cmd); }
  bool wait_matched(std::chrono::milliseconds timeout) override {
    return wait_until(timeout, [&] { return state_->matched() > 0 && command_->matched() > 0; });
  }
  std::uint64_t overflowed() const noexcept override {
    return states_.overflowed() + wrenches_.overflowed();
  }
  std::uint64_t malformed() const noexcept override {
    return state_->malformed() + (wrench_ ? wrench_->malformed() : 0);
  }

 private:
  std::shared_ptr<Bus> bus_;  // declared first: destroyed after the readers and the writer
  Mailbox<DeviceJoints> states_;
  Mailbox<DeviceWrench> wrenches_;
  std::unique_ptr<JointsWriter> command_;
  std::unique_ptr<Subscription> state_, wrench_;
};

class BusDeviceServerLink final : public DeviceServerLink {
 public:
  BusDeviceServerLink(std::shared_ptr<Bus> bus, const DeviceEndpoint& w)
      : bus_(std::move(bus)), commands_(w.depth) {
    DeviceBus& d = device_bus(*bus_);
    state_ = d.joints_writer(leaf_topic(w, kMeasuredJs), w.joint_names, DeviceQos::kSensorData);
    if (w.side == "follower") wrench_ = d.wrench_writer(leaf_topic(w, kMeasuredCf), w.base_frame);
    operating_ = d.operating_state_writer(leaf_topic(w, kOperatingState));
    command_ = d.joints_reader(leaf_topic(w, kServoJf), w.joint_names, DeviceQos::kSensorData,
                               [this](const DeviceJoints& c) { commands_.push(c); });
  }
  ~BusDeviceServerLink() override {
    command_.reset();  // no handler call after this
    state_.reset();
    wrench_.reset();
    operating_.reset();
  }
  bool publish_state(const DeviceJoints& s) noexcept override { return state_->publish(s); }
  bool publish_wrench(const DeviceWrench& w) noexcept override {
    return wrench_ != nullptr && wrench_->publish(w);
  }
  bool publish_operating_state(const DeviceOperatingState& s) noexcept override {
    return operating_->publish(s);
  }
  bool take_command(DeviceJoints& out) noexcept override { return commands_.take(out); }
  bool wait_matched(std::chrono::milliseconds timeout) override {
    return wait_until(timeout, [&] { return command_->matched() > 0 && state_->matched() > 0; });
  }
  std::uint64_t overflowed() const noexcept override { return commands_.overflowed(); }
  std::uint64_t malformed() const noexcept override { return command_->malformed(); }

 private:
  std::shared_ptr<Bus> bus_;  // declared first: destroyed after the readers and writers
  Mailbox<DeviceJoints> commands_;
  std::unique_ptr<JointsWriter> state_;
  std::unique_ptr<WrenchWriter> wrench_;
  std::unique_ptr<OperatingStateWriter> operating_;
  std::unique_ptr<Subscription> command_;
};

}  // namespace

std::unique_ptr<DeviceClientLink> make_device_client_link(std::shared_ptr<Bus> bus,
                                                          const DeviceEndpoint& where) {
  if (!bus) throw DdsError("device boundary: no bus");
  check_endpoint(where);  // before the mailboxes are sized
  return std::make_unique<BusDeviceClientLink>(std::move(bus), where);
}

std::unique_ptr<DeviceServerLink> make_device_server_link(std::shared_ptr<Bus> bus,
                                                          const DeviceEndpoint& where) {
  if (!bus) throw DdsError("device boundary: no bus");
  check_endpoint(where);  // before the mailboxes are sized
  return std::make_unique<BusDeviceServerLink>(std::move(bus), where);
}

}  // namespace teleop::transport
