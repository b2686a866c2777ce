# The Cyclone DDS transport (system.md, "Layout"): the only library that links ddsc and the
# IDL-generated types. Built only when the Debian packages cyclonedds-dev and
# cyclonedds-tools are installed (the top level does find_package(CycloneDDS QUIET)); the
# core library and the batch simulator never need it.
if(CycloneDDS_FOUND)
  # idlc emits C; the project itself is C++ only.
  enable_language(C)

  # Interface target carrying the generated teleop.c/teleop.h (from idl/teleop.idl).
  idlc_generate(TARGET teleop_idl FILES ${PROJECT_SOURCE_DIR}/idl/teleop.idl)

  # The generated C is compiled on its own, without teleop_warnings: it is not ours to
  # keep warning-clean.
  add_library(teleop_idl_types OBJECT)
  target_link_libraries(teleop_idl_types PRIVATE teleop_idl CycloneDDS::ddsc)

  add_library(teleop_transport src/transport/dds_state_link.cpp src/transport/bus_state_link.cpp
    $<TARGET_OBJECTS:teleop_idl_types>)
  add_library(teleop::transport ALIAS teleop_transport)
  # Public: only the DDS-free headers under common/include. Private: the RAII header
  # beside the source and the generated header.
  target_include_directories(teleop_transport
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/transport
            $<TARGET_PROPERTY:teleop_idl,INTERFACE_INCLUDE_DIRECTORIES>)
  # PRIVATE: no public header includes a DDS header (for this static library CMake still
  # passes ddsc on to the final link, as it must).
  target_link_libraries(teleop_transport PRIVATE CycloneDDS::ddsc teleop_warnings)
  add_dependencies(teleop_transport teleop_idl_generate)
endif()
