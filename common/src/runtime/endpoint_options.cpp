#include "endpoint_options.hpp"

namespace teleop::runtime {

void add_device_option(CLI::App& app, std::string& device, control::Role role) {
  const char* side = role == control::Role::kLeader ? "leader" : "follower";
  app.add_option("--device", device,
                 std::string("where this side's device is: internal (simulated in this process, "
                             "the default) or external (teleop-device or a driver behind the "
                             "device boundary, docs/devices.md); overrides the scenario's "
                             "device.") +
                     side)
      ->check(CLI::IsMember({"internal", "external"}));
}

void apply_device_option(config::Scenario& s, control::Role role, const std::string& device) {
  if (device.empty()) return;
  (role == control::Role::kLeader ? s.device.leader_external : s.device.follower_external) =
      device == "external";
}

}  // namespace teleop::runtime
