find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per test_*.cpp file, linked with only the layers it tests (a test of a
# lower layer cannot include a higher one, as for the library). Tests that start programs
# find them through TELEOP_BIN_DIR; data under tests/data through TELEOP_TEST_DATA.
#   teleop_test(NAME LIBS lib... [PROGRAMS prog...] [SERIAL])
# Labels (docs/testing.md, "Labels"): `unit` for the cases that assert no real-time figure
# (CI runs them again under ASan/UBSan), `realtime` for the SERIAL ones, which do.
function(teleop_test name)
  cmake_parse_arguments(T "SERIAL" "" "LIBS;PROGRAMS" ${ARGN})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main
    Threads::Threads teleop_warnings)
  target_compile_definitions(${name} PRIVATE
    TELEOP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TELEOP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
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

set(TELEOP_ALL_PROGRAMS teleop teleop-leader teleop-follower teleop-channel)

teleop_test(test_release_time LIBS teleop::delay)
teleop_test(test_fls LIBS teleop::control)
teleop_test(test_controllers LIBS teleop::control)
# The exact delay boundary of the linear one-joint loop (docs/sweep.md).
teleop_test(test_delay_boundary LIBS teleop::control)
teleop_test(test_baselines LIBS teleop::config)
teleop_test(test_models LIBS teleop::config)
# Spatial arms from URDF through KDL (docs/models.md §8).
teleop_test(test_kdl LIBS teleop::config PROGRAMS teleop teleop-cut-trajectory)
# The URDF document checked before urdfdom and kdl_parser read it (docs/models.md §8).
teleop_test(test_urdf_check LIBS teleop::model PROGRAMS teleop)
teleop_test(test_cut_metrics LIBS teleop::sim)
teleop_test(test_integrator LIBS teleop::config)
teleop_test(test_alloc LIBS teleop::config)
# The actuators' torque and force limits (docs/models.md §7).
teleop_test(test_actuator_limits LIBS teleop::config PROGRAMS teleop)
teleop_test(test_profiles LIBS teleop::config PROGRAMS teleop)
teleop_test(test_config LIBS teleop::config PROGRAMS teleop teleop-leader)
teleop_test(test_golden LIBS teleop::io)
# Values in configuration errors shown in full (issue 22).
teleop_test(test_error_values LIBS teleop::config)
# The registry of controller and delay types, and plugins: four small plugins built from
# registry_test_plugin.cpp (a good one, another ABI version, no entry points, one whose
# registration throws), as teleop_add_plugin() builds them for an installed package.
teleop_test(test_registry LIBS teleop::config)
include(${PROJECT_SOURCE_DIR}/cmake/teleopPlugin.cmake)
foreach(variant IN ITEMS 1 2 3 4)
  set(plugin registry_test_plugin_${variant})
  teleop_add_plugin(${plugin} ${CMAKE_CURRENT_SOURCE_DIR}/registry_test_plugin.cpp)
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
teleop_test(test_cli LIBS nlohmann_json::nlohmann_json PROGRAMS teleop)
# DDS Security's PKI without DDS (issue 13): make, check, spoil.
teleop_test(test_pki LIBS teleop::security teleop::config PROGRAMS teleop)
# The mode of every file and directory at the moment it is created (issue 22), by LD_PRELOAD.
add_library(create_mode_probe MODULE ${CMAKE_CURRENT_SOURCE_DIR}/create_mode_probe.cpp)
target_link_libraries(create_mode_probe PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(create_mode_probe PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_pki create_mode_probe)
target_compile_definitions(test_pki PRIVATE
  TELEOP_CREATE_PROBE="$<TARGET_FILE:create_mode_probe>")
teleop_test(test_report LIBS nlohmann_json::nlohmann_json PROGRAMS teleop)
# teleop sweep (docs/sweep.md): the exact boundary by sweep, --resume, shards, GNU parallel.
teleop_test(test_sweep LIBS nlohmann_json::nlohmann_json PROGRAMS teleop)
teleop_test(test_deploy LIBS nlohmann_json::nlohmann_json PROGRAMS ${TELEOP_ALL_PROGRAMS})
teleop_test(test_threads LIBS teleop::runtime)
teleop_test(test_channel_core LIBS teleop::runtime)
teleop_test(test_peer_protocol LIBS teleop::runtime)
teleop_test(test_runtime_alloc LIBS teleop::runtime)
teleop_test(test_recorder LIBS teleop::runtime)
# The MCAP writer and reader (issue 25; docs/recording.md).
teleop_test(test_mcap LIBS teleop::io)
teleop_test(test_run_logs LIBS teleop::runtime PROGRAMS ${TELEOP_ALL_PROGRAMS} SERIAL)
teleop_test(test_actuator_limits_run LIBS nlohmann_json::nlohmann_json
  PROGRAMS ${TELEOP_ALL_PROGRAMS} SERIAL)

# A test_*.cpp file that is not listed above is a mistake: say so at configure time.
file(GLOB TELEOP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${TELEOP_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(NOT TARGET ${name})
    message(FATAL_ERROR "tests/${name}.cpp is not registered in tests/CMakeLists.txt")
  endif()
endforeach()

include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/recording.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/citations.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/compose.cmake)
