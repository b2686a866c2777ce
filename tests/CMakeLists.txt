find_package(GTest REQUIRED)
include(GoogleTest)

# The folders (docs/testing.md, "Layout"): unit/<layer>/ holds the tests of one library
# layer that start no program, system/ the tests that start the programs, scripts/ the
# tests of the project's scripts, support/ what tests share (headers, the forged-sample
# and flooding participants, test plugins). One test binary per test_*.cpp file, named
# after it, linked with only the layers it tests (a test of a lower layer cannot include a
# higher one, as for the library). Tests that start programs find them through
# TELEOP_BIN_DIR; data under tests/data through TELEOP_TEST_DATA.
#   teleop_test(DIR/NAME LIBS lib... [PROGRAMS prog...] [SERIAL])   (the source DIR/NAME.cpp)
# Labels (docs/testing.md, "Labels"): `unit` for the cases that assert no real-time figure
# (CI runs them again under ASan/UBSan), `realtime` for the SERIAL ones, which do.
set(TELEOP_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR})
function(teleop_test path)
  cmake_parse_arguments(T "SERIAL" "" "LIBS;PROGRAMS" ${ARGN})
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${TELEOP_TESTS_DIR}/${path}.cpp)
  target_include_directories(${name} PRIVATE ${TELEOP_TESTS_DIR}/support)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main
    Threads::Threads teleop_warnings)
  target_compile_definitions(${name} PRIVATE
    TELEOP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TELEOP_TEST_DATA="${TELEOP_TESTS_DIR}/data")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(T_PROGRAMS)
    add_dependencies(${name} ${T_PROGRAMS})
  endif()
  if(T_SERIAL)
    # End-to-end cases that start the real programs over DDS: one at a time with the other
    # DDS tests, and alone on the machine (timing).
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains LABELS realtime)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS unit)
  endif()
endfunction()

set(TELEOP_ALL_PROGRAMS teleop teleop-leader teleop-follower teleop-channel teleop-device)

teleop_test(unit/delay/test_release_time LIBS teleop::delay)
teleop_test(unit/control/test_fls LIBS teleop::control)
teleop_test(unit/control/test_controllers LIBS teleop::control)
# The exact delay boundary of the linear one-joint loop (docs/sweep.md).
teleop_test(unit/control/test_delay_boundary LIBS teleop::control)
# The baselines' defining properties (wave variables, TDPA; docs/control.md).
teleop_test(unit/sim/test_baselines LIBS teleop::config)
teleop_test(unit/model/test_models LIBS teleop::config)
# Spatial arms from URDF through KDL (docs/models.md §8).
teleop_test(system/test_kdl LIBS teleop::config teleop::util_private PROGRAMS teleop teleop-cut-trajectory)
# The URDF document checked before urdfdom and kdl_parser read it (docs/models.md §8).
teleop_test(system/test_urdf_check LIBS teleop::model_private teleop::util_private PROGRAMS teleop)
teleop_test(unit/sim/test_cut_metrics LIBS teleop::sim)
teleop_test(unit/sim/test_integrator LIBS teleop::config)
teleop_test(unit/sim/test_alloc LIBS teleop::config)
teleop_test(unit/sim/test_device_boundary LIBS teleop::config)
# The actuators' torque and force limits (docs/models.md §7).
teleop_test(system/test_actuator_limits LIBS teleop::config PROGRAMS teleop)
teleop_test(system/test_profiles LIBS teleop::config PROGRAMS teleop)
teleop_test(system/test_config LIBS teleop::config PROGRAMS teleop teleop-leader)
teleop_test(unit/io/test_golden LIBS teleop::io)
# Values in configuration errors shown in full (issue 22).
teleop_test(unit/config/test_error_values LIBS teleop::config teleop::util_private)
# The registry of controller and delay types, and plugins: four small plugins built from
# registry_test_plugin.cpp (a good one, another ABI version, no entry points, one whose
# registration throws), as teleop_add_plugin() builds them for an installed package.
teleop_test(unit/config/test_registry LIBS teleop::config)
include(${PROJECT_SOURCE_DIR}/cmake/teleopPlugin.cmake)
foreach(variant IN ITEMS 1 2 3 4)
  set(plugin registry_test_plugin_${variant})
  teleop_add_plugin(${plugin} ${TELEOP_TESTS_DIR}/support/registry_test_plugin.cpp)
  target_compile_definitions(${plugin} PRIVATE TELEOP_TEST_PLUGIN=${variant})
  target_link_libraries(${plugin} PRIVATE teleop_warnings)
  set_target_properties(${plugin} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_dependencies(test_registry ${plugin})
endforeach()
target_compile_definitions(test_registry PRIVATE
  TELEOP_TEST_PLUGIN_GOOD="$<TARGET_FILE:registry_test_plugin_1>"
  TELEOP_TEST_PLUGIN_WRONG_ABI="$<TARGET_FILE:registry_test_plugin_2>"
  TELEOP_TEST_PLUGIN_NONE="$<TARGET_FILE:registry_test_plugin_3>"
  TELEOP_TEST_PLUGIN_THROWS="$<TARGET_FILE:registry_test_plugin_4>")
# teleop-channel's configuration, read before any DDS participant (docs/channel.md, "Code"):
# a bad --pair-set refused with DDS unusable, and the plugins loaded once (plugin variant 5).
teleop_test(system/test_channel_config LIBS teleop::runtime ${CMAKE_DL_LIBS} PROGRAMS teleop-channel)
teleop_add_plugin(registry_test_plugin_5 ${TELEOP_TESTS_DIR}/support/registry_test_plugin.cpp)
target_compile_definitions(registry_test_plugin_5 PRIVATE TELEOP_TEST_PLUGIN=5)
target_link_libraries(registry_test_plugin_5 PRIVATE teleop_warnings)
set_target_properties(registry_test_plugin_5 PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_channel_config registry_test_plugin_5)
target_compile_definitions(test_channel_config PRIVATE
  TELEOP_TEST_PLUGIN_COUNTING="$<TARGET_FILE:registry_test_plugin_5>")
teleop_test(system/test_cli LIBS nlohmann_json::nlohmann_json PROGRAMS ${TELEOP_ALL_PROGRAMS})
# run_main (src/runtime/run_main.hpp): every error class to its exit code and one stderr line.
teleop_test(unit/runtime/test_run_main LIBS teleop::runtime_private)
# DDS Security's PKI without DDS (issue 13): make, check, spoil.
teleop_test(system/test_pki LIBS teleop::security teleop::config PROGRAMS teleop)
# The mode of every file and directory at the moment it is created (issue 22), by LD_PRELOAD.
add_library(create_mode_probe MODULE ${TELEOP_TESTS_DIR}/support/create_mode_probe.cpp)
target_link_libraries(create_mode_probe PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(create_mode_probe PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_pki create_mode_probe)
target_compile_definitions(test_pki PRIVATE
  TELEOP_CREATE_PROBE="$<TARGET_FILE:create_mode_probe>")
teleop_test(system/test_report LIBS nlohmann_json::nlohmann_json PROGRAMS teleop)
# teleop sweep (docs/sweep.md): the exact boundary by sweep, --resume, shards, GNU parallel.
teleop_test(system/test_sweep LIBS nlohmann_json::nlohmann_json PROGRAMS teleop)
teleop_test(system/test_deploy LIBS nlohmann_json::nlohmann_json PROGRAMS ${TELEOP_ALL_PROGRAMS})
teleop_test(unit/runtime/test_threads LIBS teleop::runtime)
# The programs' loaders throw their exit code and print nothing (docs/architecture.md, "Errors").
teleop_test(unit/runtime/test_program LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_channel_core LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_peer_protocol LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_runtime_alloc LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_endpoint_loop LIBS teleop::runtime_private)
# The device boundary's names, keys and sample check (docs/devices.md).
teleop_test(unit/runtime/test_device_check LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_device_loop LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_device_runner LIBS teleop::runtime_private)
teleop_test(unit/runtime/test_recorder LIBS teleop::runtime_private)
# teleop view's Foxglove protocol pieces (docs/view.md).
teleop_test(unit/runtime/test_foxglove LIBS teleop::runtime_private)
# The MCAP writer and reader (issue 25; docs/recording.md).
teleop_test(unit/io/test_mcap LIBS teleop::io)
# A recording as run logs for teleop merge/report FILE.mcap (docs/recording.md).
teleop_test(unit/io/test_mcap_run_logs LIBS teleop::runtime_private)
teleop_test(system/test_mcap_input LIBS nlohmann_json::nlohmann_json teleop::runtime
  PROGRAMS ${TELEOP_ALL_PROGRAMS} SERIAL)
# `teleop run`'s plan: the command lines of a run, without starting it (tools/run_plan.hpp).
teleop_test(unit/tools/test_run_plan LIBS teleop_run_plan)
# `teleop run --record`: DIR/run.mcap read back with the programs' counts (issue 25).
teleop_test(system/test_run_record LIBS teleop::io PROGRAMS ${TELEOP_ALL_PROGRAMS} SERIAL)
teleop_test(system/test_run_logs LIBS teleop::io PROGRAMS ${TELEOP_ALL_PROGRAMS} SERIAL)
teleop_test(system/test_actuator_limits_run LIBS nlohmann_json::nlohmann_json
  PROGRAMS ${TELEOP_ALL_PROGRAMS} SERIAL)

include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/recording.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/citations.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/compose.cmake)

# A test_*.cpp file that is not registered here or in the .cmake files above is a mistake:
# say so at configure time.
file(GLOB_RECURSE TELEOP_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/system/test_*.cpp)
# (test_fastdds_transport exists only with TELEOP_WITH_FASTDDS.)
foreach(src ${TELEOP_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(NOT TARGET ${name} AND NOT (name STREQUAL "test_fastdds_transport" AND NOT TELEOP_WITH_FASTDDS))
    file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
    message(FATAL_ERROR "tests/${rel} is not registered in tests/CMakeLists.txt")
  endif()
endforeach()
file(GLOB TELEOP_TESTS_LOOSE ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
if(TELEOP_TESTS_LOOSE)
  message(FATAL_ERROR "tests/: sources belong in unit/<layer>/, system/ or support/: ${TELEOP_TESTS_LOOSE}")
endif()
