find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary per test_*.cpp file in this folder. Tests that start programs find them
# through TELEOP_BIN_DIR; data under tests/data through TELEOP_TEST_DATA.
file(GLOB TELEOP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${TELEOP_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE teleop::core teleop::runtime GTest::gtest GTest::gtest_main
    Threads::Threads teleop_warnings)
  target_compile_definitions(${name} PRIVATE
    TELEOP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    TELEOP_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # Tests that run the programs need them built first.
  add_dependencies(${name} teleop teleop-leader teleop-follower teleop-channel)
  if(name STREQUAL "test_run_logs")
    # Its end-to-end cases start the real programs over DDS: one at a time with the other
    # DDS tests, and alone on the machine (timing).
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
      PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()
include(${CMAKE_CURRENT_SOURCE_DIR}/dds.cmake)
