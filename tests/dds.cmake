# The Cyclone DDS transport test.
add_executable(test_dds_transport ${TELEOP_TESTS_DIR}/unit/transport/test_dds_transport.cpp)
target_link_libraries(test_dds_transport PRIVATE teleop::transport GTest::gtest
  GTest::gtest_main Threads::Threads teleop_warnings)
target_include_directories(test_dds_transport PRIVATE ${TELEOP_TESTS_DIR}/support)
# The test points CYCLONEDDS_URI at config/dds/loopback.xml under the source tree.
target_compile_definitions(test_dds_transport PRIVATE
  TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(test_dds_transport PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
# ctest -j runs each test case as its own process; domain ids come from the pid, so two
# concurrent cases could land on one domain and see each other's endpoints (the
# no-peer timeout test would then fail). The lock keeps these cases one at a time.
gtest_discover_tests(test_dds_transport DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 RESOURCE_LOCK teleop_dds_domains LABELS "unit;dds")

# Fast DDS and the two vendors on the wire (issue 12; docs/transport.md): cross-vendor round
# trips, reports and partitions, the over-bound sample from a raw Fast DDS writer, the
# allocation-free publish/receive path, and pair readers deleted under a flood (the teardown). It uses fastddsgen's generated header for the raw
# writer; the types' code is in teleop::transport. Domains 200..229, under the lock.
if(TELEOP_WITH_FASTDDS)
  add_executable(test_fastdds_transport ${TELEOP_TESTS_DIR}/unit/transport/test_fastdds_transport.cpp)
  target_link_libraries(test_fastdds_transport PRIVATE teleop::transport fastrtps fastcdr
    GTest::gtest GTest::gtest_main Threads::Threads teleop_warnings)
  target_include_directories(test_fastdds_transport PRIVATE ${CMAKE_BINARY_DIR}/common/fastdds_idl
    ${TELEOP_TESTS_DIR}/support)
  target_compile_definitions(test_fastdds_transport PRIVATE TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(test_fastdds_transport PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_dependencies(test_fastdds_transport teleop_fastdds_generate)
  gtest_discover_tests(test_fastdds_transport DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 120 RESOURCE_LOCK teleop_dds_domains LABELS "unit;dds")
endif()

# The forged-sample publisher of the fault suite and the security tests.
add_executable(sample_injector ${TELEOP_TESTS_DIR}/support/sample_injector.cpp)
target_link_libraries(sample_injector PRIVATE teleop::transport CLI11::CLI11 teleop_warnings)
set_target_properties(sample_injector PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
# The forged-command sender of the device-boundary runs (system/test_device_runs.cpp).
add_executable(device_injector ${TELEOP_TESTS_DIR}/support/device_injector.cpp)
target_link_libraries(device_injector PRIVATE teleop::transport CLI11::CLI11 teleop_warnings)
set_target_properties(device_injector PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
# The participant that floods the state topics with ever new keys (issue 22; system/test_flood.cpp).
add_executable(instance_flooder ${TELEOP_TESTS_DIR}/support/instance_flooder.cpp)
target_link_libraries(instance_flooder PRIVATE teleop::transport teleop::security CLI11::CLI11
  teleop_warnings)
set_target_properties(instance_flooder PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

# teleop_program_test(system/NAME LIBS lib...): a GoogleTest binary that starts the real programs
# (and sample_injector), each case a ctest of its own. RUN_SERIAL: three 1 kHz processes
# need the two cores to themselves, or timing-based assertions (measured delays, watchdog)
# would depend on whatever else ctest runs at the same moment; the lock keeps the DDS
# domains of concurrent cases apart.
function(teleop_program_test path)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${TELEOP_TESTS_DIR}/${path}.cpp)
  target_include_directories(${name} PRIVATE ${TELEOP_TESTS_DIR}/support)
  target_link_libraries(${name} PRIVATE ${T_LIBS} nlohmann_json::nlohmann_json GTest::gtest
    GTest::gtest_main Threads::Threads teleop_warnings)
  target_compile_definitions(${name} PRIVATE
    TELEOP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    TELEOP_TEST_BIN_DIR="${CMAKE_BINARY_DIR}/tests"
    TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    $<$<BOOL:${TELEOP_WITH_FASTDDS}>:TELEOP_HAVE_FASTDDS=1>)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_dependencies(${name} teleop teleop-leader teleop-follower teleop-channel sample_injector)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains LABELS "realtime;dds")
endfunction()

# The runtime's integration tests (issue 3, "Tests"): the real programs over loopback DDS,
# each test on a domain of its own.
teleop_program_test(system/test_runtime_integration LIBS teleop::core)

# Runs across the device boundary (issue 24; docs/devices.md): teleop-device beside the
# endpoints, forged commands from device_injector.
teleop_program_test(system/test_device_runs LIBS teleop::core)
add_dependencies(test_device_runs teleop-device device_injector)

# The fault suite (issue 10): one fault per case against the real programs, forged samples
# from sample_injector. Serial for the same reasons as the integration tests.
teleop_program_test(system/test_fault_suite LIBS teleop::util)
# Instance floods (issue 22): a participant publishing ever new keys at a high rate, plain and
# with the leader-0 key; memory, lateness and the drop counters of the real programs.
teleop_program_test(system/test_flood LIBS teleop::runtime teleop::security teleop::transport)
add_dependencies(test_flood instance_flooder)

# Three hosts on one machine (issue 4, item 3; docs/deploy.md): deploy/netns/run.sh puts the
# three programs in network namespaces of their own, joined by a bridge, and runs the paper
# scenario with constant 50 ms delays (4 s) on the given domain, with the given run.sh options.
# It needs root and `ip netns`; without them it exits 77, which ctest reports as skipped. The
# namespaces' network is isolated, the lock and RUN_SERIAL are for the two cores, as for the
# loopback runtime tests. The script's own deadlines (about 50 s per case at worst) stay
# inside the TIMEOUT, so it always gets to tear its network down.
function(teleop_netns_test name domain)
  add_test(NAME ${name}
    COMMAND ${PROJECT_SOURCE_DIR}/deploy/netns/run.sh --bin-dir ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
      --config ${PROJECT_SOURCE_DIR}/config/paper.json --domain ${domain} --duration 4
      --delay 0.05 ${ARGN})
  set_tests_properties(${name} PROPERTIES
    SKIP_RETURN_CODE 77 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains TIMEOUT 240
    LABELS "realtime;dds")
endfunction()

# Once with runtime.clock_sync synchronized and once with none; domain 64.
teleop_netns_test(runtime_netns_three_hosts 64)
# The vendors mixed on the wire (issue 12; docs/transport.md): leader and follower on Fast DDS,
# the channel on Cyclone DDS, each with its own LAN profile. One case, synchronized clocks.
if(TELEOP_WITH_FASTDDS)
  teleop_netns_test(runtime_netns_three_hosts_mixed_vendors 66
    --cases sync --transport fastdds:cyclonedds:fastdds)
endif()

# The installed package as another project uses it (issue 11; docs/architecture.md,
# "Installing"): tests/system/install_example.sh installs this build to a temporary prefix, builds
# examples/custom_controller/ against it with find_package(teleop CONFIG), and runs the
# example's plugin through the installed teleop sim, check and a 4 s teleop run (its own
# domain, 100..199, from the pid). Serial: the run is three 1 kHz processes, and the
# example's build uses both cores.
add_test(NAME install_example
  COMMAND ${TELEOP_TESTS_DIR}/system/install_example.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
# The example is compiled and linked with this build's flags: a sanitizer build
# (scripts/test --sanitize) installs instrumented static libraries, which link only into
# an instrumented program.
set_tests_properties(install_example PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE
  ENVIRONMENT "CMAKE=${CMAKE_COMMAND};TELEOP_EXAMPLE_CXX_FLAGS=${CMAKE_CXX_FLAGS};TELEOP_EXAMPLE_LINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
  RESOURCE_LOCK teleop_dds_domains LABELS "realtime;dds")

# DDS Security (issue 13; docs/security.md): the secure paper run against `teleop sim`, a
# stranger without credentials, the leader's permissions, every bad credential (exit 3 with
# the file and the reason), and the wire seen through an AF_PACKET socket in a network
# namespace the test makes for itself (skipped without root). Serial like the other runtime
# tests; its own domains (160..199, under the lock).
teleop_program_test(system/test_security_runtime LIBS teleop::security teleop::transport OpenSSL::Crypto)

# teleop run stopped from outside (issue 22): SIGINT during its start exits 130 with nothing
# left running; --secure's throw-away PKI has no CA key during the run, and the one a run
# killed by SIGKILL leaves is removed by the next --secure run. Domains 20..99 like the others.
teleop_program_test(system/test_run_signals LIBS nlohmann_json::nlohmann_json)

# The same three hosts with DDS Security (issue 13, test 6): a PKI from `teleop pki init`, each
# host with only its own key (`teleop pki export`; the rest hidden from its program by a tmpfs
# in its mount namespace). One case, synchronized clocks.
teleop_netns_test(runtime_netns_three_hosts_secure 65 --cases sync --secure)
# The same on Fast DDS (issue 12): all on Fast DDS with its LAN profile and the same PKI files.
if(TELEOP_WITH_FASTDDS)
  teleop_netns_test(runtime_netns_three_hosts_secure_fastdds 67
    --cases sync --secure --transport fastdds:fastdds:fastdds)
endif()

# The device boundary's wire (issue 24; docs/devices.md): its types round trip on Cyclone, on
# Fast DDS and across, over-size arrays dropped and counted, other joint names flagged. A raw
# Cyclone writer uses idlc's C of the generated wire IDL. Domains 200..229, under the lock.
add_executable(test_device_link ${TELEOP_TESTS_DIR}/unit/transport/test_device_link.cpp)
target_link_libraries(test_device_link PRIVATE teleop::transport CycloneDDS::ddsc GTest::gtest
  GTest::gtest_main Threads::Threads teleop_warnings)
# The generated headers only (the types' code is in teleop::transport).
target_include_directories(test_device_link PRIVATE
  $<TARGET_PROPERTY:teleop_ros2_idl_c,INTERFACE_INCLUDE_DIRECTORIES> ${TELEOP_TESTS_DIR}/support)
add_dependencies(test_device_link teleop_ros2_idl_c_generate)
target_compile_definitions(test_device_link PRIVATE TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(test_device_link PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_device_link DISCOVERY_TIMEOUT 60
  PROPERTIES TIMEOUT 120 RESOURCE_LOCK teleop_dds_domains LABELS "unit;dds")

# The device boundary of a real run checked by clients nobody here wrote (issue 24;
# docs/devices.md, "Checked by"): ros2_fastdds_reader is a plain Fast DDS program on the
# fastddsgen -typeros2 types only.
if(TELEOP_WITH_FASTDDS)
  # The object library brings the generated code and its include folder.
  add_executable(ros2_fastdds_reader ${TELEOP_TESTS_DIR}/support/ros2_fastdds_reader.cpp)
  target_link_libraries(ros2_fastdds_reader PRIVATE teleop_fastdds_ros2_types fastrtps fastcdr
    teleop_warnings)
  add_dependencies(ros2_fastdds_reader teleop_fastdds_ros2_generate)
  set_target_properties(ros2_fastdds_reader PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  # device_wire_run (the fixture device_wire): `teleop run --device both` captured on lo with
  # ros2_fastdds_reader joined, into build/device_wire; then one ctest per client on it:
  # tshark (discovery), the Fast DDS reader's samples and @foxglove/rosmsg2-serialization's
  # decoding of the captured payloads, each against the devices' CSV logs
  # (tests/system/device_wire_clients.sh). Skipped (77) without dumpcap, tshark or node.
  set(TELEOP_DEVICE_WIRE_DIR ${CMAKE_BINARY_DIR}/device_wire)
  set(TELEOP_DEVICE_WIRE_SH ${TELEOP_TESTS_DIR}/system/device_wire_clients.sh)
  add_test(NAME device_wire_run COMMAND ${TELEOP_DEVICE_WIRE_SH} run
    ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${CMAKE_BINARY_DIR}/tests ${TELEOP_DEVICE_WIRE_DIR})
  set_tests_properties(device_wire_run PROPERTIES FIXTURES_SETUP device_wire
    SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains
    LABELS "realtime;dds")
  add_test(NAME device_wire_tshark COMMAND ${TELEOP_DEVICE_WIRE_SH} tshark
    ${TELEOP_DEVICE_WIRE_DIR})
  add_test(NAME device_wire_fastdds_reader COMMAND ${TELEOP_DEVICE_WIRE_SH} fastdds
    ${TELEOP_DEVICE_WIRE_DIR})
  add_test(NAME device_wire_rosmsg2 COMMAND ${TELEOP_DEVICE_WIRE_SH} rosmsg2
    ${TELEOP_DEVICE_WIRE_DIR} ${CMAKE_BINARY_DIR}/js/node_modules)
  set_tests_properties(device_wire_tshark device_wire_fastdds_reader PROPERTIES
    FIXTURES_REQUIRED device_wire SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS "realtime;dds")
  set_tests_properties(device_wire_rosmsg2 PROPERTIES FIXTURES_REQUIRED "device_wire;teleop_npm"
    SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS "realtime;dds")
endif()
