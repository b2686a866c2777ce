cmake_minimum_required(VERSION 3.22)
project(teleop VERSION 0.1.0 LANGUAGES CXX)

option(TELEOP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TELEOP_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TELEOP_FUZZ "Build the fuzz targets with libFuzzer, ASan and UBSan (clang; scripts/fuzz)" OFF)
option(TELEOP_WERROR "Treat compiler warnings as errors (scripts/test and scripts/demo set it)" OFF)
# A second transport, Fast DDS, interoperating with Cyclone DDS on the wire (docs/transport.md):
# needs libfastrtps-dev and fastddsgen (with a Java runtime); scripts/test and scripts/demo set it.
option(TELEOP_WITH_FASTDDS "Build the Fast DDS transport (--transport fastdds)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)
# The layers as shared libraries, libteleop_<layer>.so.0.1 (SOVERSION major.minor: a 0.x
# minor version may change the ABI), instead of the static archives; docs/architecture.md,
# "Installing", says what is promised. The installed programs then find them in ../lib.
option(BUILD_SHARED_LIBS "Build the layer libraries as shared libraries" OFF)
if(BUILD_SHARED_LIBS)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()
# The compile commands database for clang-tidy (scripts/tidy) and editors.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Everything we need comes from Debian packages; nothing is downloaded.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# The distributed runtime (idl/, transport, the three programs) is the product: required.
find_package(CycloneDDS REQUIRED)
find_package(OpenSSL 3 REQUIRED)  # libcrypto: the PKI of DDS Security (docs/security.md)
if(TELEOP_WITH_FASTDDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
endif()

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
add_subdirectory(device)

# ---- install and export (docs/architecture.md, "Installing") ------------------------------
# The library's headers and archives are installed by common/CMakeLists.txt; here the
# programs, the files they need at run time, and the package config.
include(CMakePackageConfigHelpers)
set(TELEOP_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/teleop)
# Exported too, as teleop::teleop, teleop::teleop-leader, …: a project built against the
# package finds the programs through the package (examples/custom_controller/).
install(TARGETS teleop teleop-leader teleop-follower teleop-channel teleop-device
  EXPORT teleopTargets
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Scenarios, WAN presets and the DDS configurations; an installed `teleop run` finds
# <prefix>/share/teleop/config/dds/loopback.xml from <prefix>/bin.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/teleop/config)
install(EXPORT teleopTargets NAMESPACE teleop:: DESTINATION ${TELEOP_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/teleopConfig.cmake.in
  ${PROJECT_BINARY_DIR}/teleopConfig.cmake INSTALL_DESTINATION ${TELEOP_INSTALL_CMAKEDIR}
  PATH_VARS CMAKE_INSTALL_DATADIR)
# 0.x: a minor version may change the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/teleopConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/teleopConfig.cmake
              ${PROJECT_BINARY_DIR}/teleopConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/teleopPlugin.cmake
  DESTINATION ${TELEOP_INSTALL_CMAKEDIR})

if(TELEOP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TELEOP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(fuzz)
