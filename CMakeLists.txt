cmake_minimum_required(VERSION 3.22)
project(teleop VERSION 0.1.0 LANGUAGES CXX)

option(TELEOP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TELEOP_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TELEOP_FUZZ "Build the fuzz targets with libFuzzer, ASan and UBSan (clang; scripts/fuzz)" OFF)
option(TELEOP_WERROR "Treat compiler warnings as errors (scripts/test and scripts/demo set it)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The compile commands database for clang-tidy (scripts/tidy) and editors.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Everything we need comes from Debian packages; nothing is downloaded.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# The distributed runtime (idl/, transport, the three programs) is the product: required.
find_package(CycloneDDS REQUIRED)

if(TELEOP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TELEOP_FUZZ needs clang (libFuzzer): CXX=clang++-14")
  endif()
  # Everything instrumented for coverage and checked; only the fuzz targets link libFuzzer.
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(teleop_warnings INTERFACE)
target_compile_options(teleop_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${TELEOP_WERROR}>:-Werror>)

add_subdirectory(common)
add_subdirectory(tools)
add_subdirectory(leader)
add_subdirectory(follower)
add_subdirectory(channel)

if(TELEOP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TELEOP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(fuzz)
