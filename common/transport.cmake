# The Cyclone DDS transport (docs/architecture.md): the only library that links ddsc and
# the IDL-generated types. Its public headers (include/teleop/transport/) include no DDS
# header; the core library and the batch simulator never need it.

# idlc emits C; the project itself is C++ only.
enable_language(C)

# Interface target carrying the generated teleop.c/teleop.h (from idl/teleop.idl).
idlc_generate(TARGET teleop_idl FILES ${PROJECT_SOURCE_DIR}/idl/teleop.idl)

# The generated C is compiled on its own, without teleop_warnings: it is not ours to keep
# warning-clean.
add_library(teleop_idl_types OBJECT)
target_link_libraries(teleop_idl_types PRIVATE teleop_idl CycloneDDS::ddsc)
set_target_properties(teleop_idl_types PROPERTIES POSITION_INDEPENDENT_CODE ON)

# PRIVATE ddsc: no public header includes a DDS header (for a static library CMake still
# passes ddsc on to the final link, as it must). Private: the RAII header beside the
# sources and the generated header.
teleop_layer(transport AREAS transport DEPS teleop::util PRIVATE_LIBS CycloneDDS::ddsc)
target_sources(teleop_transport PRIVATE $<TARGET_OBJECTS:teleop_idl_types>)
target_include_directories(teleop_transport PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/transport
  $<TARGET_PROPERTY:teleop_idl,INTERFACE_INCLUDE_DIRECTORIES>)
add_dependencies(teleop_transport teleop_idl_generate)

# The device boundary's ROS 2 types, both vendors (docs/devices.md, "Types").
include(${CMAKE_CURRENT_LIST_DIR}/ros2_msgs.cmake)

# ---- Fast DDS (TELEOP_WITH_FASTDDS; docs/transport.md) -------------------------------------
# fastddsgen generates the C++ types and their type support from the same idl/teleop.idl at
# build time. No -typeros2 (it would register teleop_idl::dds_::StateSample_) and no
# -typeobject (Cyclone rejects the type information a Fast DDS reader then announces): the
# type names are idlc's, teleop_idl::StateSample etc. Its own folder and its own object
# library: the generated teleop.h must not meet idlc's teleop.h.
# -t: its own temporary folder (ros2_msgs.cmake says why).
if(TELEOP_WITH_FASTDDS)
  set(fastdds_gen_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds_idl)
  set(fastdds_gen ${fastdds_gen_dir}/teleop.cxx ${fastdds_gen_dir}/teleop.h
    ${fastdds_gen_dir}/teleopPubSubTypes.cxx ${fastdds_gen_dir}/teleopPubSubTypes.h)
  add_custom_command(OUTPUT ${fastdds_gen}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${fastdds_gen_dir}/tmp
    COMMAND ${FASTDDSGEN} -replace -t ${fastdds_gen_dir}/tmp -d ${fastdds_gen_dir}
      ${PROJECT_SOURCE_DIR}/idl/teleop.idl
    DEPENDS ${PROJECT_SOURCE_DIR}/idl/teleop.idl
    COMMENT "fastddsgen idl/teleop.idl"
    VERBATIM)
  add_custom_target(teleop_fastdds_generate DEPENDS ${fastdds_gen})
  # The generated code and the backend that uses it; not teleop_warnings for the generated
  # files (not ours to keep warning-clean), ours are compiled with them.
  add_library(teleop_fastdds_types OBJECT ${fastdds_gen_dir}/teleop.cxx
    ${fastdds_gen_dir}/teleopPubSubTypes.cxx)
  target_link_libraries(teleop_fastdds_types PRIVATE fastrtps fastcdr)
  set_target_properties(teleop_fastdds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_library(teleop_fastdds_bus OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/src/transport/fastdds/fastdds_bus.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/transport/fastdds/fastdds_device_bus.cpp)
  target_include_directories(teleop_fastdds_bus PRIVATE ${fastdds_gen_dir} ${TELEOP_FASTDDS_ROS2_DIR}
    ${CMAKE_CURRENT_BINARY_DIR}/layer-include/transport ${CMAKE_CURRENT_BINARY_DIR}/layer-include/util)
  target_link_libraries(teleop_fastdds_bus PRIVATE fastrtps fastcdr teleop_warnings)
  set_target_properties(teleop_fastdds_bus PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_dependencies(teleop_fastdds_types teleop_fastdds_generate)
  add_dependencies(teleop_fastdds_bus teleop_fastdds_generate teleop_fastdds_ros2_generate)
  target_sources(teleop_transport PRIVATE $<TARGET_OBJECTS:teleop_fastdds_types>
    $<TARGET_OBJECTS:teleop_fastdds_bus>)
  target_link_libraries(teleop_transport PRIVATE fastrtps fastcdr)
  target_compile_definitions(teleop_transport PRIVATE TELEOP_HAVE_FASTDDS=1)
endif()
