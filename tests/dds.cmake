# The Cyclone DDS transport test. Its source is named dds_transport_test.cpp so the
# test_*.cpp glob in CMakeLists.txt does not pick it up: it needs teleop::transport, which
# exists only when Cyclone DDS was found. Without it the test is simply not built.
if(TARGET teleop_transport)
  add_executable(dds_transport_test ${CMAKE_CURRENT_SOURCE_DIR}/dds_transport_test.cpp)
  target_link_libraries(dds_transport_test PRIVATE teleop::transport GTest::gtest
    GTest::gtest_main Threads::Threads teleop_warnings)
  # The test points CYCLONEDDS_URI at config/dds/loopback.xml under the source tree.
  target_compile_definitions(dds_transport_test PRIVATE
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(dds_transport_test PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # ctest -j runs each test case as its own process; domain ids come from the pid, so two
  # concurrent cases could land on one domain and see each other's endpoints (the
  # no-peer timeout test would then fail). The lock keeps these cases one at a time.
  gtest_discover_tests(dds_transport_test DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 120 RESOURCE_LOCK teleop_dds_domains)
endif()
