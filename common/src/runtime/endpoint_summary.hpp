#pragma once

// The endpoint's summary at the end of a run (docs/runtime.md, "Files"): DIR/<role>.json, and
// on stderr what went wrong and, unless quiet, how the run went.

#include <cstdint>

#include "teleop/runtime/endpoint_loop.hpp"

namespace teleop::runtime {

struct RealtimeStatus;

/// What the summary needs beside the parts and the loop.
struct EndpointEnd {
  const RealtimeStatus& realtime;  // what enter_realtime obtained
  std::uint64_t report_failures;   // status reports the middleware refused
  bool log_ok;                     // the CSV log closed without an error
};

/// Writes <role>.json from the parts and the loop after the run, says on stderr what went
/// wrong (log I/O, rows dropped, divergence, a fault) and, unless o.quiet, a closing line.
/// Returns the exit code: 0 done or stopped by a signal, 1 failed (the summary or the log
/// not written, the plant diverged, a fault: no peer, a duplicate peer, credentials expired,
/// the external device's state lost at the end of a run not stopped by a signal).
int write_endpoint_summary(const EndpointParts& parts, const EndpointLoop& loop,
                           const config::Scenario& s, const EndpointRunOptions& o,
                           const EndpointEnd& end);

}  // namespace teleop::runtime
