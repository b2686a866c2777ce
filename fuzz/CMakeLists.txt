# Fuzz targets (issue 10; docs/testing.md, "Fuzzing"). Two ways to build them:
# - TELEOP_FUZZ=ON with clang (scripts/fuzz): libFuzzer with ASan and UBSan, coverage-guided.
# - otherwise (the ordinary g++ build): each target with replay_main.cpp, which runs the
#   seed corpus once; the ctests fuzz_<target>_corpus keep the corpora passing.
set(TELEOP_FUZZ_TARGETS fuzz_config fuzz_csv fuzz_peer_protocol fuzz_mcap)
set(fuzz_config_LIBS teleop::config)
set(fuzz_csv_LIBS teleop::io)
set(fuzz_peer_protocol_LIBS teleop::runtime_private)
set(fuzz_mcap_LIBS teleop::io)

foreach(target IN LISTS TELEOP_FUZZ_TARGETS)
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}.cpp)
  if(TELEOP_FUZZ)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
  endif()
  target_link_libraries(${target} PRIVATE ${${target}_LIBS} teleop_warnings)
  target_compile_definitions(${target} PRIVATE TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  if(TELEOP_BUILD_TESTS AND NOT TELEOP_FUZZ)
    add_test(NAME ${target}_corpus
      COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    set_tests_properties(${target}_corpus PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
endforeach()

# A short coverage-guided run of every target (scripts/fuzz in a clang build of its own
# under this build folder): the ctest the issue asks for. Skipped (77) without clang.
if(TELEOP_BUILD_TESTS AND NOT TELEOP_FUZZ)
  add_test(NAME fuzz_short
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/fuzz --build ${CMAKE_BINARY_DIR}/fuzz-clang 20)
  set_tests_properties(fuzz_short PROPERTIES LABELS fuzz TIMEOUT 1800 RUN_SERIAL TRUE
    SKIP_RETURN_CODE 77)
endif()

# The run logs are the io layer's (docs/architecture.md): the CSV fuzzer, the merge's tests
# and the io layer itself link no DDS (here, last, where every target exists).
if(TELEOP_BUILD_TESTS)
  include(${PROJECT_SOURCE_DIR}/tests/link_closure.cmake)
  teleop_add_no_dds_test(io_links_no_dds teleop_io fuzz_csv test_run_logs)
endif()
