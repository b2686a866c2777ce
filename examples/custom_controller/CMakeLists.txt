# An out-of-tree project built against the installed teleop package (README.md here):
#   cmake -S examples/custom_controller -B build-example -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.22)
project(custom_controller LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(teleop 0.1 CONFIG REQUIRED)

# The plugin: `teleop sim|run|check --plugin custom_types.so` and the three programs.
teleop_add_plugin(custom_types plugin.cpp spring_controller.cpp triangle_delay.cpp)
target_compile_options(custom_types PRIVATE -Wall -Wextra -Wpedantic)

# The same types by linking: a batch simulation of one's own on teleop::core …
add_executable(spring_sim spring_sim.cpp spring_controller.cpp triangle_delay.cpp)
target_link_libraries(spring_sim PRIVATE teleop::core)
target_compile_options(spring_sim PRIVATE -Wall -Wextra -Wpedantic)

# … and a leader program of one's own on teleop::runtime (the distributed runtime, DDS).
add_executable(spring_leader spring_leader.cpp spring_controller.cpp triangle_delay.cpp)
target_link_libraries(spring_leader PRIVATE teleop::runtime)
target_compile_options(spring_leader PRIVATE -Wall -Wextra -Wpedantic)
