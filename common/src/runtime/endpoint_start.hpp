#pragma once

// The endpoint's start-up (docs/runtime.md, "Start-up and time origin"): wait until the link
// matched the channel's endpoints (and the device's, external), then fix run time 0.

#include <atomic>

#include "teleop/runtime/endpoint_loop.hpp"

namespace teleop::runtime {

/// How the start-up ended: with a time origin to run from, or with the exit code of a run in
/// which no tick runs.
struct StartResult {
  int exit_code = -1;  // -1: ready; else 0 stopped while waiting, 3 no DDS peer, 1 too late
  TimeOrigin origin;
  bool ready() const noexcept { return exit_code < 0; }
};

/// Waits up to o.match_timeout (in slices of 100 ms, so that `stop` is honoured at once)
/// until parts.link matched and, with the device external, parts.device (a device that
/// never appears: the no-peer exit code, the message naming its topic), then fixes run time 0:
/// --start-at's, or the next whole millisecond; a link that matched after --start-at starts at the
/// next tick, and one that matched after the run's end (duration s of period h) runs none. Says so
/// on stderr.
StartResult wait_for_start(EndpointParts& parts, const EndpointRunOptions& o, double h,
                           const std::atomic<bool>& stop);

}  // namespace teleop::runtime
