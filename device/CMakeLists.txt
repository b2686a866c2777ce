# teleop-device: a thin main over teleop::runtime (docs/devices.md, "teleop-device"); its
# command line is the runtime's private CLI11 one, run by run_main.
add_executable(teleop-device main.cpp)
target_link_libraries(teleop-device PRIVATE teleop::runtime_private
  teleop_warnings)
