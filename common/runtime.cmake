# The run-time side of the three programs (docs/architecture.md): the 1 kHz endpoint loop,
# the channel's relay and its loss models, loop statistics, the CSV writer thread, the run
# logs' merge, and the command line shared by teleop-leader, teleop-follower and
# teleop-channel. Its headers include no DDS header.
teleop_layer(runtime AREAS runtime DEPS teleop::io teleop::transport teleop::security
  PUBLIC_LIBS CLI11::CLI11 Threads::Threads)
