# The ROS 2 message definitions of the recordings (msg/**/*.msg; docs/recording.md) embedded
# into teleop::runtime as the MCAP schemas: the files in msg/ are the one source.
foreach(type StateSample ChannelStats ProcessStatus)
  set(file ${PROJECT_SOURCE_DIR}/msg/teleop_msgs/${type}.msg)
  file(READ ${file} TELEOP_MSG_${type})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endforeach()
# The device boundary's types with the types they use, concatenated as ROS 2's recorders do
# (rosbag2's MCAP storage; mcap.dev, "ros2msg"): the type's .msg, then for each dependency a
# line of 80 '=', "MSG: pkg/Type" and that .msg.
function(teleop_read_msg var pkg_type)  # msg/<pkg>/msg/<Type>.msg, ending in a newline
  string(REPLACE "/" "/msg/" rel ${pkg_type})
  set(file ${PROJECT_SOURCE_DIR}/msg/${rel}.msg)
  file(READ ${file} text)
  if(NOT text MATCHES "\n$")
    string(APPEND text "\n")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
  set(${var} "${text}" PARENT_SCOPE)
endfunction()
function(teleop_ros2msg_schema var pkg_type)
  teleop_read_msg(text ${pkg_type})
  string(REPEAT "=" 80 rule)
  foreach(dep ${ARGN})
    teleop_read_msg(dep_text ${dep})
    string(APPEND text "${rule}\nMSG: ${dep}\n${dep_text}")
  endforeach()
  set(${var} "${text}" PARENT_SCOPE)
endfunction()
teleop_ros2msg_schema(TELEOP_MSG_JointState sensor_msgs/JointState
  std_msgs/Header builtin_interfaces/Time)
teleop_ros2msg_schema(TELEOP_MSG_WrenchStamped geometry_msgs/WrenchStamped
  std_msgs/Header builtin_interfaces/Time geometry_msgs/Wrench geometry_msgs/Vector3)
teleop_ros2msg_schema(TELEOP_MSG_OperatingState crtk_msgs/OperatingState
  std_msgs/Header builtin_interfaces/Time)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/runtime/ros2_types.cpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/ros2_types.cpp @ONLY)
target_sources(teleop_runtime PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/ros2_types.cpp)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/msg/ DESTINATION ${CMAKE_INSTALL_DATADIR}/teleop/msg)
