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
