# The run-time side of the three programs (docs/architecture.md): the 1 kHz endpoint loop,
# the channel's relay and its loss models, loop statistics, the CSV writer thread, the clocks,
# the real-time set-up and the
# command line shared by teleop-leader, teleop-follower and teleop-channel. Its headers
# include no DDS header and no CLI11 header: CLI11 (header-only) is private and build-only
# (src/runtime/program_options.hpp), so the installed package does not need it.
teleop_layer(runtime AREAS runtime DEPS teleop::io teleop::transport teleop::security
  PUBLIC_LIBS Threads::Threads PRIVATE_LIBS $<BUILD_INTERFACE:CLI11::CLI11>)
# The programs' mains and the in-tree tests see the private headers, run_main.hpp and
# program_options.hpp among them, which include CLI11 (never installed).
target_link_libraries(teleop_runtime_private INTERFACE CLI11::CLI11)
# teleop view's Foxglove WebSocket server (runtime/foxglove_server.cpp): websocketpp over
# standalone asio, both header-only (Debian's libwebsocketpp-dev, libasio-dev).
find_path(TELEOP_WEBSOCKETPP_INCLUDE websocketpp/server.hpp)
find_path(TELEOP_ASIO_INCLUDE asio.hpp)
if(NOT TELEOP_WEBSOCKETPP_INCLUDE OR NOT TELEOP_ASIO_INCLUDE)
  message(FATAL_ERROR "websocketpp or asio not found: install libwebsocketpp-dev libasio-dev "
                      "(scripts/lib.sh installs them)")
endif()
target_include_directories(teleop_runtime SYSTEM PRIVATE ${TELEOP_WEBSOCKETPP_INCLUDE}
  ${TELEOP_ASIO_INCLUDE})
