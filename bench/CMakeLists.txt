find_package(benchmark REQUIRED)
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE teleop::core benchmark::benchmark teleop_warnings)
target_compile_definitions(bench_core PRIVATE TELEOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
