#pragma once

// teleop-device's summary at the end of a run (docs/devices.md, "teleop-device"):
// DIR/<role>-device.json, unless quiet a closing line on stderr, and the run's faults thrown
// (run_summary.hpp).

#include <cstdint>

#include "device_loop.hpp"

namespace teleop::runtime {

struct RealtimeStatus;

/// Writes <role>-device.json and, unless o.quiet, a closing line on stderr. A run that failed
/// throws then RunError (exit 1) naming every fault, one a line: the summary or the log not
/// written, the plant diverged, no valid command in a whole run not stopped by a signal.
/// Returns when the run was done or stopped by a signal.
void write_device_summary(const DeviceParts& parts, const DeviceLoop& loop,
                          const config::Scenario& s, const DeviceRunOptions& o,
                          const RealtimeStatus& rt, bool log_ok);

}  // namespace teleop::runtime
