# The library, one target per layer (docs/architecture.md). A layer's sources are
# src/<area>/*.cpp of its areas; its headers include/teleop/<area>/. Each layer compiles
# against an include folder of its own, in the build tree, that holds links to its own
# areas' headers only, and sees the layers below it through their targets: a lower layer
# that includes a higher layer's header does not compile.
#
#   util ─┬─ model (model, env) ─┐
#         ├─ delay ── control ───┴─ sim ── config ── io ─┬─ runtime
#         └─ transport ── security ──────────────────────┘
include(GNUInstallDirs)

# teleop_layer(NAME AREAS area... [DEPS target...] [PUBLIC_LIBS lib...] [PRIVATE_LIBS lib...])
function(teleop_layer name)
  cmake_parse_arguments(L "" "" "AREAS;DEPS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  set(root ${CMAKE_CURRENT_BINARY_DIR}/layer-include/${name})
  file(MAKE_DIRECTORY ${root}/teleop)
  set(private_root ${CMAKE_CURRENT_BINARY_DIR}/layer-private/${name})
  set(sources)
  set(private_headers)
  foreach(area IN LISTS L_AREAS)
    set(link ${root}/teleop/${area})
    if(NOT IS_SYMLINK ${link})
      file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/include/teleop/${area} ${link} SYMBOLIC)
    endif()
    file(GLOB area_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/*.cpp)
    list(APPEND sources ${area_sources})
    # Private headers: src/<area>/*.hpp, never installed. The layer's sources include them by
    # their bare name or, like a public one, as "teleop/<area>/<name>.hpp" (a build-tree link);
    # in-tree tests of the internals link teleop::<layer>_private for the same.
    file(GLOB area_private CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}/*.hpp)
    foreach(header IN LISTS area_private)
      get_filename_component(file ${header} NAME)
      if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include/teleop/${area}/${file})
        message(FATAL_ERROR "src/${area}/${file} has the name of a public header of ${area}")
      endif()
      file(MAKE_DIRECTORY ${private_root}/teleop/${area})
      if(NOT IS_SYMLINK ${private_root}/teleop/${area}/${file})
        file(CREATE_LINK ${header} ${private_root}/teleop/${area}/${file} SYMBOLIC)
      endif()
      list(APPEND private_headers ${header})
    endforeach()
  endforeach()
  if(sources)
    add_library(teleop_${name} ${sources})
    target_include_directories(teleop_${name} PUBLIC
      $<BUILD_INTERFACE:${root}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(teleop_${name} PUBLIC ${L_DEPS} ${L_PUBLIC_LIBS}
      PRIVATE ${L_PRIVATE_LIBS} $<BUILD_INTERFACE:teleop_warnings>)
    # Static archives (position-independent: plugins link them) or, with BUILD_SHARED_LIBS,
    # shared libraries versioned by the package's major.minor.
    if(private_headers)
      target_include_directories(teleop_${name} PRIVATE ${private_root})
      add_library(teleop_${name}_private INTERFACE)
      target_include_directories(teleop_${name}_private INTERFACE ${private_root})
      target_link_libraries(teleop_${name}_private INTERFACE teleop_${name})
      add_library(teleop::${name}_private ALIAS teleop_${name}_private)
    endif()
    # util's private headers (src/util/*.hpp: reading an input file, numbers in messages,
    # numeric CSV, the hot clones) serve every layer above it, never an installed header.
    if(TARGET teleop_util_private AND NOT name STREQUAL "util")
      target_link_libraries(teleop_${name} PRIVATE $<BUILD_INTERFACE:teleop_util_private>)
    endif()
    set_target_properties(teleop_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON
      EXPORT_NAME ${name} VERSION ${PROJECT_VERSION}
      SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  else()
    add_library(teleop_${name} INTERFACE)
    target_include_directories(teleop_${name} INTERFACE
      $<BUILD_INTERFACE:${root}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(teleop_${name} INTERFACE ${L_DEPS} ${L_PUBLIC_LIBS})
    set_target_properties(teleop_${name} PROPERTIES EXPORT_NAME ${name})
  endif()
  add_library(teleop::${name} ALIAS teleop_${name})
endfunction()

teleop_layer(util AREAS util)
# Spatial arms from URDF (model/kdl_chain.hpp): Orocos KDL, kdl_parser and urdfdom, Debian's
# liborocos-kdl-dev, libkdl-parser-dev and liburdfdom-dev, linked by name (their CMake
# packages pull in ROS's catkin configuration); tinyxml2 (libtinyxml2-dev) for the checks of
# the document before urdfdom reads it (src/model/urdf_check.hpp).
set(TELEOP_KDL_LIBS)
foreach(lib kdl_parser orocos-kdl urdfdom_model tinyxml2)
  find_library(TELEOP_LIB_${lib} ${lib})
  if(NOT TELEOP_LIB_${lib})
    message(FATAL_ERROR "lib${lib} not found: install liborocos-kdl-dev libkdl-parser-dev "
                        "liburdfdom-dev libtinyxml2-dev (scripts/lib.sh installs them)")
  endif()
  list(APPEND TELEOP_KDL_LIBS ${lib})
endforeach()
teleop_layer(model AREAS model env DEPS teleop::util PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS ${TELEOP_KDL_LIBS})
teleop_layer(delay AREAS delay DEPS teleop::util)
teleop_layer(control AREAS control DEPS teleop::delay teleop::util PUBLIC_LIBS Eigen3::Eigen)
teleop_layer(sim AREAS sim DEPS teleop::model teleop::control teleop::delay)
# dlopen for --plugin (teleop/config/registry.hpp).
teleop_layer(config AREAS config DEPS teleop::sim PUBLIC_LIBS nlohmann_json::nlohmann_json
  PRIVATE_LIBS ${CMAKE_DL_LIBS})
# The MCAP recording format (mcap/): zstd from Debian's libzstd-dev through pkg-config, linked
# by name and private (no public header includes zstd.h).
find_package(PkgConfig REQUIRED)
pkg_check_modules(TELEOP_ZSTD REQUIRED libzstd)
teleop_layer(io AREAS io mcap DEPS teleop::config PUBLIC_LIBS nlohmann_json::nlohmann_json
  PRIVATE_LIBS ${TELEOP_ZSTD_LIBRARIES})

# teleop::core: everything a batch simulation needs, from the models to the summaries.
add_library(teleop_core INTERFACE)
target_link_libraries(teleop_core INTERFACE teleop::io)
set_target_properties(teleop_core PROPERTIES EXPORT_NAME core)
add_library(teleop::core ALIAS teleop_core)

include(${CMAKE_CURRENT_SOURCE_DIR}/transport.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/security.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/runtime.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/recording.cmake)

# ---- install and export (docs/architecture.md, "Installing") ------------------------------
# One header tree (the build tree's per-layer roots are links into it), the layer archives,
# and the exported target set teleopTargets with the namespace teleop::, so that another
# project writes find_package(teleop CONFIG) and links teleop::core or teleop::runtime.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/teleop
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS teleop_util teleop_model teleop_delay teleop_control teleop_sim teleop_config
                teleop_io teleop_core teleop_transport teleop_security teleop_runtime
  EXPORT teleopTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

