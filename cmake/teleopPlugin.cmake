# teleop_add_plugin(NAME source...): a shared library that `--plugin PATH` loads into teleop,
# teleop-leader, teleop-follower and teleop-channel (docs/config.md, "Plugins"). It links the
# static config layer (and what it needs) into itself, so that it loads into any of the
# programs, and keeps those copies to itself (--exclude-libs): the only symbols it exports
# are teleop_plugin_abi and teleop_register, which TELEOP_PLUGIN in teleop/config/registry.hpp
# defines.
function(teleop_add_plugin name)
  add_library(${name} MODULE ${ARGN})
  target_link_libraries(${name} PRIVATE teleop::config)
  set_target_properties(${name} PROPERTIES PREFIX "" CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  target_link_options(${name} PRIVATE "LINKER:--exclude-libs,ALL" "LINKER:--no-undefined")
endfunction()
