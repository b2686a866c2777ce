// teleop-device: one side's simulated device over the device boundary (docs/devices.md,
// "teleop-device"), a thin main over teleop::runtime under run_main.
#include "teleop/runtime/run_main.hpp"
#include "teleop/runtime/device_runner.hpp"

int main(int argc, char** argv) {
  return teleop::runtime::run_main(
      "teleop-device", argc, argv,
      "teleop-device: one side's simulated device (the follower's arm, environment and force "
      "sensor, or the leader's haptic device and operator model) at 1/h Hz over the device "
      "boundary's ROS 2 topics, for an endpoint run with --device external",
      teleop::runtime::device_program);
}
