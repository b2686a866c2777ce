# The run-time side of the three programs (system.md, "Layout"): the 1 kHz endpoint loop,
# the channel's scheduler and loss models, loop statistics, the CSV writer thread, and the
# command line shared by teleop-leader, teleop-follower and teleop-channel. Everything under
# src/runtime/ belongs to it. It links the DDS transport; its headers still include no DDS
# header.
file(GLOB TELEOP_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/runtime/*.cpp)
add_library(teleop_runtime ${TELEOP_RUNTIME_SOURCES})
add_library(teleop::runtime ALIAS teleop_runtime)
target_include_directories(teleop_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(teleop_runtime PUBLIC teleop::core teleop::transport CLI11::CLI11
  Threads::Threads PRIVATE teleop_warnings)
