#pragma once

// The fields of the report wire types (idl/teleop.idl: ProcessStatus, ChannelStats), listed
// once for both transports: a conversion is X(field) over the list, on Cyclone DDS's C
// structs (m.field) or Fast DDS's C++ classes (m.field()). Each list holds the numeric
// fields, in IDL order; ProcessStatus's string `role` is each transport's own (a char array
// in one, a fixed_string in the other). A field added to the IDL and to StatusReport or
// ChannelStatsReport is added here, and both transports carry it.

// clang-format off
// ProcessStatus, besides `role`.
#define TELEOP_STATUS_FIELDS(X)                                                          \
  X(pair) X(mode) X(run_time_s) X(coupling) X(measured_delay_s) X(tracking_error)       \
  X(ticks) X(overruns) X(rejected) X(samples_received) X(safe_hold_entries) X(lost)     \
  X(fault)

// ChannelStats.
#define TELEOP_STATS_FIELDS(X)                                                           \
  X(pair) X(direction) X(received) X(forwarded) X(dropped) X(duplicated)                \
  X(upstream_lost) X(queue_depth) X(applied_delay_s) X(release_error_p50_us)            \
  X(release_error_p99_us) X(release_error_max_us)
// clang-format on
