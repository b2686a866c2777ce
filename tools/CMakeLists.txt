# `teleop run`'s plan (the command lines of a run, a pure function; run_plan.hpp) in a
# library of its own, so that test_run_plan checks it without the rest of `teleop`.
add_library(teleop_run_plan STATIC run_plan.cpp)
target_include_directories(teleop_run_plan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(teleop_run_plan PUBLIC teleop::config PRIVATE teleop::transport
  teleop_warnings)
add_executable(teleop teleop_main.cpp command_support.cpp sim_command.cpp run_command.cpp
  run_processes.cpp run_status.cpp run_results.cpp
  merge_command.cpp check_command.cpp exact_boundary.cpp report_command.cpp report_inputs.cpp report_script.cpp report_process.cpp
  pki_command.cpp sweep_command.cpp sweep_spec.cpp sweep_verdict.cpp sweep_table.cpp sweep_run.cpp
  sweep_merge.cpp sweep_report.cpp record_command.cpp view_command.cpp recording_input.cpp)
# teleop::runtime brings teleop::core, the DDS transport (the status reader of `teleop run`),
# CLI11 and Threads; teleop::runtime_private its run_main (src/runtime/run_main.hpp) and
# program_bus.hpp; teleop::util_private file_input.hpp (sweep_spec.cpp).
target_link_libraries(teleop PRIVATE teleop_run_plan teleop::runtime_private teleop::core
  teleop::util_private CLI11::CLI11 Threads::Threads teleop_warnings)
# `teleop run` falls back to this tree's config/dds/loopback.xml when it is not found beside
# the build tree.
# Installed, it finds the one under share/teleop/config/dds/ first.
target_compile_definitions(teleop PRIVATE TELEOP_VERSION="${PROJECT_VERSION}"
  TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TELEOP_INSTALL_DATADIR="${CMAKE_INSTALL_DATADIR}/teleop")

# The Franka cutting experiment's operator trajectory (config/experiment_panda_operator.csv;
# docs/models.md §10): a thin main over KdlChain's inverse kinematics.
add_executable(teleop-cut-trajectory cut_trajectory.cpp)
target_link_libraries(teleop-cut-trajectory PRIVATE teleop::model teleop_warnings)
