# The device boundary's types (docs/devices.md, "Types"), generated at build time from the
# ROS 2 message definitions in msg/ (the one source):
#   .msg --rosidl translate --to idl--> ROS 2 IDL (module pkg::msg, struct Type)
#        --cmake/ros2_dds_idl.py--> the DDS IDL ROS 2 puts on the wire
#                                   (module pkg::msg::dds_, struct Type_) --idlc--> C (Cyclone)
#        ROS 2 IDL --fastddsgen -typeros2--> C++ registered as pkg::msg::dds_::Type_ (Fast DDS)
# Both vendors therefore name the types as ROS 2 does, sensor_msgs::msg::dds_::JointState_.

# Debian's rosidl (python3-rosidl, rosidl-tools) is installed for Debian's python3, not for
# whatever python3 comes first on PATH.
find_program(TELEOP_ROSIDL rosidl REQUIRED)
find_program(TELEOP_ROSIDL_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

# pkg/Type, dependencies first.
set(TELEOP_ROS2_MSGS builtin_interfaces/Time std_msgs/Header geometry_msgs/Vector3
  geometry_msgs/Wrench geometry_msgs/WrenchStamped sensor_msgs/JointState crtk_msgs/OperatingState)
set(ros2_idl_dir ${CMAKE_CURRENT_BINARY_DIR}/ros2_idl)      # rosidl's IDL
set(ros2_dds_idl_dir ${CMAKE_CURRENT_BINARY_DIR}/ros2_dds_idl)  # the wire IDL
set(ros2_dds_script ${PROJECT_SOURCE_DIR}/cmake/ros2_dds_idl.py)

# pkg/Type → the variables named pkg_var and type_var.
function(teleop_ros2_split msg pkg_var type_var)
  string(REPLACE "/" ";" parts ${msg})
  list(GET parts 0 pkg)
  list(GET parts 1 type)
  set(${pkg_var} ${pkg} PARENT_SCOPE)
  set(${type_var} ${type} PARENT_SCOPE)
endfunction()

set(ros2_idl_files "")
set(ros2_dds_idl_files "")
foreach(msg ${TELEOP_ROS2_MSGS})
  teleop_ros2_split(${msg} pkg type)
  set(src ${PROJECT_SOURCE_DIR}/msg/${pkg}/msg/${type}.msg)
  set(idl ${ros2_idl_dir}/${pkg}/msg/${type}.idl)
  set(dds_idl ${ros2_dds_idl_dir}/${pkg}/msg/${type}_.idl)
  add_custom_command(OUTPUT ${idl}
    COMMAND ${TELEOP_ROSIDL} translate --to idl -o ${ros2_idl_dir}/${pkg} ${pkg}
      ${PROJECT_SOURCE_DIR}/msg/${pkg}:msg/${type}.msg
    DEPENDS ${src}
    COMMENT "rosidl translate --to idl msg/${pkg}/msg/${type}.msg"
    VERBATIM)
  add_custom_command(OUTPUT ${dds_idl}
    COMMAND ${TELEOP_ROSIDL_PYTHON} ${ros2_dds_script} ${ros2_idl_dir} ${pkg}/msg/${type}.idl
      ${ros2_dds_idl_dir}
    DEPENDS ${idl} ${ros2_dds_script}
    COMMENT "ros2_dds_idl ${pkg}/msg/${type}_.idl"
    VERBATIM)
  list(APPEND ros2_idl_files ${idl})
  list(APPEND ros2_dds_idl_files ${dds_idl})
endforeach()
add_custom_target(teleop_ros2_idl DEPENDS ${ros2_idl_files} ${ros2_dds_idl_files})

# Cyclone: C from the wire IDL, in ros2_dds_idl's tree (<pkg>/msg/<Type>_.h, as the generated
# files include each other). Compiled on its own, not ours to keep warning-clean.
idlc_generate(TARGET teleop_ros2_idl_c FILES ${ros2_dds_idl_files} BASE_DIR ${ros2_dds_idl_dir}
  INCLUDES ${ros2_dds_idl_dir})
add_dependencies(teleop_ros2_idl_c_generate teleop_ros2_idl)
add_library(teleop_ros2_types OBJECT)
target_link_libraries(teleop_ros2_types PRIVATE teleop_ros2_idl_c CycloneDDS::ddsc)
set_target_properties(teleop_ros2_types PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_sources(teleop_transport PRIVATE $<TARGET_OBJECTS:teleop_ros2_types>)
target_include_directories(teleop_transport PRIVATE
  $<TARGET_PROPERTY:teleop_ros2_idl_c,INTERFACE_INCLUDE_DIRECTORIES>)
add_dependencies(teleop_transport teleop_ros2_idl_c_generate)

# Fast DDS: fastddsgen -typeros2 on rosidl's IDL (what a ROS 2 user's own Fast DDS program
# would do) registers the types as pkg::msg::dds_::Type_. One run per package, into
# fastdds_ros2/<pkg>/msg/ (the generated headers include "std_msgs/msg/Header.h"); a run
# also writes the included packages' files into its folder, which are not compiled there.
# -cs: IDL is case-insensitive by default for fastddsgen, and WrenchStamped has a member
# `wrench` of type `Wrench`. -t: fastddsgen preprocesses each input and each included file into
# <tmp>/<File>.idl.cc, /tmp by default: two runs at once (two packages include std_msgs/Header,
# or two builds on one machine) overwrite each other's and the build fails with a missing or
# broken generated file. Each run gets its own folder.
if(TELEOP_WITH_FASTDDS)
  set(fastdds_ros2_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds_ros2)
  set(TELEOP_FASTDDS_ROS2_DIR ${fastdds_ros2_dir})
  set(TELEOP_FASTDDS_ROS2_SOURCES "")
  set(pkgs "")
  foreach(msg ${TELEOP_ROS2_MSGS})
    teleop_ros2_split(${msg} pkg type)
    list(APPEND pkgs ${pkg})
  endforeach()
  list(REMOVE_DUPLICATES pkgs)
  foreach(pkg ${pkgs})
    set(inputs "")
    set(outputs "")
    foreach(msg ${TELEOP_ROS2_MSGS})
      teleop_ros2_split(${msg} p type)
      if(p STREQUAL pkg)
        list(APPEND inputs ${ros2_idl_dir}/${pkg}/msg/${type}.idl)
        set(o ${fastdds_ros2_dir}/${pkg}/msg/${type})
        list(APPEND outputs ${o}.cxx ${o}.h ${o}PubSubTypes.cxx ${o}PubSubTypes.h)
        list(APPEND TELEOP_FASTDDS_ROS2_SOURCES ${o}.cxx ${o}PubSubTypes.cxx)
      endif()
    endforeach()
    add_custom_command(OUTPUT ${outputs}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${fastdds_ros2_dir}/${pkg}/msg
        ${fastdds_ros2_dir}/${pkg}/tmp
      COMMAND ${FASTDDSGEN} -typeros2 -cs -replace -I ${ros2_idl_dir} -t ${fastdds_ros2_dir}/${pkg}/tmp
        -d ${fastdds_ros2_dir}/${pkg}/msg
        ${inputs}
      DEPENDS ${ros2_idl_files}
      WORKING_DIRECTORY ${ros2_idl_dir}
      COMMENT "fastddsgen -typeros2 ${pkg}"
      VERBATIM)
  endforeach()
  add_custom_target(teleop_fastdds_ros2_generate DEPENDS ${TELEOP_FASTDDS_ROS2_SOURCES})
  add_library(teleop_fastdds_ros2_types OBJECT ${TELEOP_FASTDDS_ROS2_SOURCES})
  target_include_directories(teleop_fastdds_ros2_types PUBLIC ${fastdds_ros2_dir})
  target_link_libraries(teleop_fastdds_ros2_types PRIVATE fastrtps fastcdr)
  set_target_properties(teleop_fastdds_ros2_types PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_dependencies(teleop_fastdds_ros2_types teleop_fastdds_ros2_generate)
  target_sources(teleop_transport PRIVATE $<TARGET_OBJECTS:teleop_fastdds_ros2_types>)
endif()
