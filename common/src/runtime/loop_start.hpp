#pragma once

// What the endpoints' and teleop-device's start-ups share (docs/runtime.md, "Start-up and time
// origin"): the options every real-time loop takes from the command line, the match wait in
// slices that honour a stop, run time 0, and the loop thread's real-time set-up. Private to the
// runtime layer; the endpoint's start-up is endpoint_start.hpp, the device's device_runner.cpp.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>

#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/realtime.hpp"

namespace teleop::runtime {

/// The loop's options from the command line's (the bus's security and expiry set apart).
void copy_loop_options(const ProgramOptions& po, LoopRunOptions& o);

/// The end of a match wait of timeout_s from now.
std::chrono::steady_clock::time_point match_deadline(double timeout_s);

/// Whether `link` (anything with wait_matched(milliseconds): a StateLink, a device link)
/// matched before `end`, waiting in slices of 100 ms so that `stop` is honoured at once;
/// false also when stop was set.
template <class Link>
bool wait_matched(Link& link, std::chrono::steady_clock::time_point end,
                  const std::atomic<bool>& stop) {
  bool matched = false;
  while (!matched && !stop.load() && std::chrono::steady_clock::now() < end)
    matched = link.wait_matched(std::chrono::milliseconds(100));
  return matched;
}

/// Run time 0 on both clocks once matched: --start-at's (start_at_ns > 0), or the next whole
/// millisecond. Matched after it, the run starts at the next tick (first_tick, said on
/// stderr as a progress line). Throws RunError (exit 1) when the run, duration s of period h,
/// was over before then: "the run (D s from --start-at) was over before <matched> matched; no
/// tick ran".
TimeOrigin start_origin(const std::string& program, std::int64_t start_at_ns, double h,
                        double duration, const std::string& matched);

/// After the helper threads started: DDS's receive threads promoted to o.rx_priority and the
/// calling thread made the loop's (o.rt_priority, locked memory); what it obtained, for the
/// summary's "realtime".
RealtimeStatus enter_loop_realtime(const std::string& program, const LoopRunOptions& o);

}  // namespace teleop::runtime
