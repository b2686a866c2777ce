#pragma once

// The endpoint's summary at the end of a run (docs/runtime.md, "Files"): DIR/<role>.json, unless
// quiet a closing line on stderr, and the run's faults thrown (run_summary.hpp).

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

/// Writes <role>.json from the parts and the loop after the run and, unless o.quiet, a closing
/// line on stderr (and warnings: log rows dropped, samples of another wire version refused). A
/// run that failed throws then RunError (exit 1) naming every fault, one a line: the summary or
/// the log not written, the plant diverged, a fault (no peer, a duplicate peer,
/// credentials expired, the external device's state lost at the end of a run not stopped by a
/// signal). Returns when the run was done or stopped by a signal.
void write_endpoint_summary(const EndpointParts& parts, const EndpointLoop& loop,
                            const config::Scenario& s, const EndpointRunOptions& o,
                            const EndpointEnd& end);

}  // namespace teleop::runtime
