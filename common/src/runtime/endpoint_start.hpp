#pragma once

// The endpoint's start-up (docs/runtime.md, "Start-up and time origin"): wait until the link
// matched the channel's endpoints (and the device's, external), then fix run time 0.

#include <atomic>
#include <optional>

#include "teleop/runtime/endpoint_loop.hpp"

namespace teleop::runtime {

/// Waits up to o.match_timeout (in slices of 100 ms, so that `stop` is honoured at once)
/// until parts.link matched and, with the device external, parts.device, then fixes run time
/// 0 (start_origin, loop_start.hpp): --start-at's, or the next whole millisecond; a link that
/// matched after --start-at starts at the next tick. Returns nothing when `stop` was set while
/// waiting. Throws transport::DdsError (exit 3) when the channel's endpoints or the device did
/// not match in time (the message names the topics), RunError (exit 1) when the run (duration
/// s of period h) was over before they matched. Unless o.quiet, says on stderr what it waits
/// for.
std::optional<TimeOrigin> wait_for_start(EndpointParts& parts, const EndpointRunOptions& o,
                                         double h, const std::atomic<bool>& stop);

}  // namespace teleop::runtime
