# The run-time side of the three programs (docs/architecture.md): the 1 kHz endpoint loop,
# the channel's relay and its loss models, loop statistics, the CSV writer thread, the clocks,
# the real-time set-up and the
# command line shared by teleop-leader, teleop-follower and teleop-channel. Its headers
# include no DDS header and no CLI11 header: CLI11 (header-only) is private and build-only
# (src/runtime/program_options.hpp), so the installed package does not need it.
teleop_layer(runtime AREAS runtime DEPS teleop::io teleop::transport teleop::security
  PUBLIC_LIBS Threads::Threads PRIVATE_LIBS $<BUILD_INTERFACE:CLI11::CLI11>)
