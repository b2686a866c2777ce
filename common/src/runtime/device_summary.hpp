#pragma once

// teleop-device's summary at the end of a run (docs/devices.md, "teleop-device"):
// DIR/<role>-device.json, and on stderr what went wrong and, unless quiet, how the run went.

#include <cstdint>

#include "device_loop.hpp"

namespace teleop::runtime {

struct RealtimeStatus;

/// Writes <role>-device.json; says on stderr what went wrong (log I/O, divergence, no valid
/// command in the whole run) and, unless o.quiet, a closing line. Returns the exit code: 0
/// done or stopped by a signal, 1 failed (the summary or the log not written, the plant
/// diverged, never a valid command).
int write_device_summary(const DeviceParts& parts, const DeviceLoop& loop,
                         const config::Scenario& s, const DeviceRunOptions& o,
                         const RealtimeStatus& rt, bool log_ok);

}  // namespace teleop::runtime
