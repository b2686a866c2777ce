add_library(teleop_core
  src/robot_model.cpp
  src/planar2.cpp
  src/planar_chain.cpp
  src/operator_model.cpp
  src/delay_profile.cpp
  src/release_time.cpp
  src/numeric_csv.cpp
  src/trace_delay.cpp
  src/ou_delay.cpp
  src/fuzzy_system.cpp
  src/controller.cpp
  src/endpoint.cpp
  src/plant_stepper.cpp
  src/planar2_rk4.cpp
  src/json_reader.cpp
  src/scenario.cpp
  src/metrics.cpp
  src/trajectory_log.cpp
  src/simulation.cpp
  src/summary.cpp
)
add_library(teleop::core ALIAS teleop_core)
target_include_directories(teleop_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# Public headers use Eigen and nlohmann::json types.
target_link_libraries(teleop_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE teleop_warnings)
include(${CMAKE_CURRENT_SOURCE_DIR}/transport.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/runtime.cmake)
