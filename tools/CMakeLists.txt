add_executable(teleop teleop_main.cpp sim_command.cpp check_command.cpp report_command.cpp
  report_inputs.cpp report_script.cpp report_process.cpp)
target_link_libraries(teleop PRIVATE teleop::core CLI11::CLI11 Threads::Threads teleop_warnings)
