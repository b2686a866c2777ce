// The endpoint's end of the device boundary over any Bus with a DeviceBus
// (transport::make_device_client_link, device_link.hpp) until the transport layer's own
// generic links (common/src/transport/device_link.cpp, the wire's work of issue 24) are
// merged: a weak definition, so that theirs replaces it at link time without a conflict;
// this file goes once they are in. Lock-free mailboxes between the receive threads and the
// tick, as the state link's (bus_state_link.cpp).

#include <atomic>
#include <thread>

#include "teleop/transport/device_link.hpp"
#include "teleop/util/spsc_ring.hpp"

namespace teleop::transport {
namespace {

class BusDeviceClientLink final : public DeviceClientLink {
 public:
  BusDeviceClientLink(std::shared_ptr<Bus> bus, const DeviceEndpoint& where)
      : bus_(std::move(bus)),
        states_(static_cast<std::size_t>(where.depth)),
        wrenches_(static_cast<std::size_t>(where.depth)) {
    DeviceBus& d = device_bus(*bus_);
    auto topic = [&](const char* leaf) {
      return ros_to_dds_topic(device_topic(where.ros_namespace, where.pair, where.side, leaf));
    };
    command_ = d.joints_writer(topic(kServoJf), where.joint_names, DeviceQos::kSensorData);
    state_in_ = d.joints_reader(topic(kMeasuredJs), where.joint_names, DeviceQos::kSensorData,
                                [this](const DeviceJoints& s) {
                                  if (!states_.try_push(s)) overflowed_.fetch_add(1);
                                });
    if (where.side == "follower")
      wrench_in_ = d.wrench_reader(topic(kMeasuredCf), [this](const DeviceWrench& w) {
        if (!wrenches_.try_push(w)) overflowed_.fetch_add(1);
      });
  }
  ~BusDeviceClientLink() override {
    wrench_in_.reset();  // no handler call after this
    state_in_.reset();
    command_.reset();
  }

  bool take_state(DeviceJoints& out) noexcept override { return states_.try_pop(out); }
  bool take_wrench(DeviceWrench& out) noexcept override { return wrenches_.try_pop(out); }
  bool send_command(const DeviceJoints& cmd) noexcept override { return command_->publish(cmd); }
  bool wait_matched(std::chrono::milliseconds timeout) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (state_in_->matched() > 0 && command_->matched() > 0) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::uint64_t overflowed() const noexcept override { return overflowed_.load(); }
  std::uint64_t malformed() const noexcept override {
    return state_in_->malformed() + (wrench_in_ ? wrench_in_->malformed() : 0);
  }

 private:
  std::shared_ptr<Bus> bus_;  // declared first: destroyed after the readers and the writer
  util::SpscRing<DeviceJoints> states_;
  util::SpscRing<DeviceWrench> wrenches_;
  std::atomic<std::uint64_t> overflowed_{0};
  std::unique_ptr<JointsWriter> command_;
  std::unique_ptr<Subscription> state_in_, wrench_in_;
};

}  // namespace

[[gnu::weak]] std::unique_ptr<DeviceClientLink> make_device_client_link(
    std::shared_ptr<Bus> bus, const DeviceEndpoint& where) {
  return std::make_unique<BusDeviceClientLink>(std::move(bus), where);
}

}  // namespace teleop::transport
