find_package(benchmark REQUIRED)
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE teleop::core benchmark::benchmark teleop_warnings)
target_compile_definitions(bench_core PRIVATE TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The bare two-hop relay of bench/runtime_bench.sh.
add_executable(relay_probe relay_probe.cpp)
target_link_libraries(relay_probe PRIVATE teleop::runtime CLI11::CLI11 teleop_warnings)

# The platform's wake-up floor of bench/runtime_bench.sh (no project code: a bare loop).
add_executable(sleep_floor sleep_floor.cpp)
target_link_libraries(sleep_floor PRIVATE teleop_warnings)

if(TELEOP_BUILD_TESTS)
  # The benchmark's analysis on a synthetic run (every verdict and ratio known).
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME runtime_bench_report_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_runtime_bench_report.py)
  set_tests_properties(runtime_bench_report_test PROPERTIES LABELS unit)
  # The benchmark script end to end, shortest form (bench/smoke_test.sh): a broken script
  # or a missing figure fails; slow figures do not. Domains 100.. and 109..111: none of the
  # other DDS tests use them, and the lock keeps it away from those tests anyway.
  add_test(NAME runtime_bench_smoke
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
      ${CMAKE_BINARY_DIR}/bench-smoke)
  set_tests_properties(runtime_bench_smoke PROPERTIES
    RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains TIMEOUT 180 LABELS "realtime;dds"
    SKIP_RETURN_CODE 77)  # SCHED_FIFO refused here: smoke_test.sh says why
  # The soak benchmark's analysis on synthetic samples (bench/soak_report.py), and the
  # benchmark itself in its short form (bench/soak_smoke.sh, 20 s on domain 113).
  add_test(NAME soak_report_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_soak_report.py)
  set_tests_properties(soak_report_test PROPERTIES LABELS unit)
  # The recording cost benchmark's analysis on a synthetic run (bench/record_cost_report.py).
  add_test(NAME record_cost_report_test
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_record_cost_report.py)
  set_tests_properties(record_cost_report_test PROPERTIES LABELS unit)
  add_test(NAME soak_smoke
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/soak_smoke.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
      ${CMAKE_BINARY_DIR}/soak-smoke)
  set_tests_properties(soak_smoke PROPERTIES
    RUN_SERIAL TRUE RESOURCE_LOCK teleop_dds_domains TIMEOUT 120 LABELS "realtime;dds")
endif()
