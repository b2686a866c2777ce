// The device's end of the boundary over any Bus with a DeviceBus
// (transport::make_device_server_link, device_link.hpp) until the transport layer's own
// generic links (common/src/transport/device_link.cpp, the wire's work of issue 24) are
// merged: a weak definition, as endpoint_device_link.cpp's client link, so that theirs
// replaces it at link time; this file goes once they are in. Lock-free mailbox between the
// receive thread and the tick.

#include <atomic>
#include <thread>

#include "teleop/transport/device_link.hpp"
#include "teleop/util/spsc_ring.hpp"

namespace teleop::transport {
namespace {

class BusDeviceServerLink final : public DeviceServerLink {
 public:
  BusDeviceServerLink(std::shared_ptr<Bus> bus, const DeviceEndpoint& where)
      : bus_(std::move(bus)), commands_(static_cast<std::size_t>(where.depth)) {
    DeviceBus& d = device_bus(*bus_);
    auto topic = [&](const char* leaf) {
      return ros_to_dds_topic(device_topic(where.ros_namespace, where.pair, where.side, leaf));
    };
    state_ = d.joints_writer(topic(kMeasuredJs), where.joint_names, DeviceQos::kSensorData);
    if (where.side == "follower") wrench_ = d.wrench_writer(topic(kMeasuredCf), where.base_frame);
    op_state_ = d.operating_state_writer(topic(kOperatingState));
    command_in_ = d.joints_reader(topic(kServoJf), where.joint_names, DeviceQos::kSensorData,
                                  [this](const DeviceJoints& c) {
                                    if (!commands_.try_push(c)) overflowed_.fetch_add(1);
                                  });
  }
  ~BusDeviceServerLink() override {
    command_in_.reset();  // no handler call after this
    op_state_.reset();
    wrench_.reset();
    state_.reset();
  }

  bool publish_state(const DeviceJoints& s) noexcept override { return state_->publish(s); }
  bool publish_wrench(const DeviceWrench& w) noexcept override {
    return wrench_ && wrench_->publish(w);
  }
  bool publish_operating_state(const DeviceOperatingState& s) noexcept override {
    return op_state_->publish(s);
  }
  bool take_command(DeviceJoints& out) noexcept override { return commands_.try_pop(out); }
  bool wait_matched(std::chrono::milliseconds timeout) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (state_->matched() > 0 && command_in_->matched() > 0) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::uint64_t overflowed() const noexcept override { return overflowed_.load(); }
  std::uint64_t malformed() const noexcept override { return command_in_->malformed(); }

 private:
  std::shared_ptr<Bus> bus_;  // declared first: destroyed after the readers and the writers
  util::SpscRing<DeviceJoints> commands_;
  std::atomic<std::uint64_t> overflowed_{0};
  std::unique_ptr<JointsWriter> state_;
  std::unique_ptr<WrenchWriter> wrench_;
  std::unique_ptr<OperatingStateWriter> op_state_;
  std::unique_ptr<Subscription> command_in_;
};

}  // namespace

[[gnu::weak]] std::unique_ptr<DeviceServerLink> make_device_server_link(
    std::shared_ptr<Bus> bus, const DeviceEndpoint& where) {
  return std::make_unique<BusDeviceServerLink>(std::move(bus), where);
}

}  // namespace teleop::transport
