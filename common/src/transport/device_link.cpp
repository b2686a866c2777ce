#include "teleop/transport/device_link.hpp"

#include "teleop/transport/dds_error.hpp"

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

DeviceBus& device_bus(Bus& bus) {
  DeviceBus* d = bus.device();
  if (d == nullptr)
    throw DdsError("this transport has no device boundary topics (docs/devices.md)");
  return *d;
}

}  // namespace teleop::transport
