# The ROS 2 message definitions of the recordings (msg/teleop_msgs/*.msg; docs/recording.md)
# embedded into teleop::runtime as the MCAP schemas: the files in msg/ are the one source.
foreach(type StateSample ChannelStats ProcessStatus)
  set(file ${PROJECT_SOURCE_DIR}/msg/teleop_msgs/${type}.msg)
  file(READ ${file} TELEOP_MSG_${type})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${file})
endforeach()
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/runtime/ros2_types.cpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/generated/ros2_types.cpp @ONLY)
target_sources(teleop_runtime PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/ros2_types.cpp)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/msg/ DESTINATION ${CMAKE_INSTALL_DATADIR}/teleop/msg)
