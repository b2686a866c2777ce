# The recording checked by clients nobody here wrote (issue 25; docs/testing.md, "Recording").
# mcap_npm_ci (the fixture) installs tests/js/package-lock.json's packages into the build
# folder with `npm ci` (nothing when they are already there); mcap_clients records a short
# real run and reads it with @mcap/core and @foxglove/rosmsg2-serialization. Without node or
# npm both are skipped (77). Serial, under the DDS lock, like the other runtime tests.
set(TELEOP_JS_DIR ${CMAKE_BINARY_DIR}/js)
add_test(NAME mcap_npm_ci COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/js/npm_ci.sh ${TELEOP_JS_DIR})
set_tests_properties(mcap_npm_ci PROPERTIES FIXTURES_SETUP teleop_npm SKIP_RETURN_CODE 77
  TIMEOUT 600 LABELS "realtime;dds")
add_test(NAME mcap_clients COMMAND ${TELEOP_TESTS_DIR}/system/mcap_clients.sh
  ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${TELEOP_JS_DIR}/node_modules)
set_tests_properties(mcap_clients PROPERTIES FIXTURES_REQUIRED teleop_npm SKIP_RETURN_CODE 77
  TIMEOUT 240 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains LABELS "realtime;dds")
# The same over Fast DDS (recorder and programs), where the build has it.
if(TELEOP_WITH_FASTDDS)
  add_test(NAME mcap_clients_fastdds COMMAND ${TELEOP_TESTS_DIR}/system/mcap_clients.sh
    ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${TELEOP_JS_DIR}/node_modules fastdds)
  set_tests_properties(mcap_clients_fastdds PROPERTIES FIXTURES_REQUIRED teleop_npm
    SKIP_RETURN_CODE 77 TIMEOUT 240 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains
    LABELS "realtime;dds")
endif()
# `teleop view` checked by @foxglove/ws-protocol's client during a short run (docs/view.md).
add_test(NAME view_clients COMMAND ${TELEOP_TESTS_DIR}/system/view_clients.sh
  ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${TELEOP_JS_DIR}/node_modules)
set_tests_properties(view_clients PROPERTIES FIXTURES_REQUIRED teleop_npm SKIP_RETURN_CODE 77
  TIMEOUT 240 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains LABELS "realtime;dds")
if(TELEOP_WITH_FASTDDS)
  add_test(NAME view_clients_fastdds COMMAND ${TELEOP_TESTS_DIR}/system/view_clients.sh
    ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${TELEOP_JS_DIR}/node_modules fastdds)
  set_tests_properties(view_clients_fastdds PROPERTIES FIXTURES_REQUIRED teleop_npm
    SKIP_RETURN_CODE 77 TIMEOUT 240 RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains
    LABELS "realtime;dds")
endif()
