#include "endpoint_start.hpp"

#include <chrono>
#include <cmath>
#include <iostream>

#include "teleop/runtime/program.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::runtime {
namespace {

// Whether the link (a StateLink, a DeviceClientLink) matched before match_end; false also
// when stop was set.
template <class Link>
bool wait_matched(Link& link, std::chrono::steady_clock::time_point match_end,
                  const std::atomic<bool>& stop) {
  bool matched = false;
  while (!matched && !stop.load() && std::chrono::steady_clock::now() < match_end)
    matched = link.wait_matched(std::chrono::milliseconds(100));
  return matched;
}

// The channel's endpoints and, with the device external, the device's, within
// o.match_timeout of now; says on stderr which did not match.
bool wait_for_peers(EndpointParts& parts, const EndpointRunOptions& o,
                    const std::atomic<bool>& stop) {
  const std::string& program = parts.program;
  const auto match_end = std::chrono::steady_clock::now() +
                         std::chrono::milliseconds(std::llround(o.match_timeout * 1e3));
  if (!o.quiet) std::cerr << program << ": waiting for the channel's DDS endpoints\n";
  if (!wait_matched(*parts.link, match_end, stop)) {
    if (stop.load()) return false;
    std::cerr << program << ": no DDS peer within " << o.match_timeout << " s: " << parts.out_topic
              << " has no reader or " << parts.in_topic
              << " no writer (is teleop-channel running on the same domain with the same "
                 "DDS configuration? Cyclone and Fast DDS programs need the matching "
                 "CYCLONEDDS_URI and TELEOP_FASTDDS_PROFILES)\n";
    return false;
  }
  if (!parts.device) return true;
  if (!o.quiet) std::cerr << program << ": waiting for the device on " << parts.state_topic << "\n";
  if (!wait_matched(*parts.device, match_end, stop)) {
    if (stop.load()) return false;
    std::cerr << program << ": no device within " << o.match_timeout << " s: " << parts.state_topic
              << " has no writer or the commands no reader (is "
              << "teleop-device, or the driver, running for the " << parts.role_name << " of pair "
              << o.pair << " on the same domain, namespace " << parts.boundary.ros_namespace
              << "?)\n";
    return false;
  }
  return true;
}

// Run time 0 on both clocks: --start-at's, or (own origin) the next whole millisecond; the
// channel uses its own origin too.
TimeOrigin time_origin(std::int64_t start_at_ns) {
  TimeOrigin origin;
  if (start_at_ns > 0) {
    origin.real_t0 = start_at_ns;
    origin.mono_t0 = monotonic_from_realtime(start_at_ns);
  } else {
    origin.mono_t0 = (monotonic_ns() / 1'000'000 + 1) * 1'000'000;
    origin.real_t0 = realtime_ns() + (origin.mono_t0 - monotonic_ns());
  }
  return origin;
}

}  // namespace

StartResult wait_for_start(EndpointParts& parts, const EndpointRunOptions& o, double h,
                           const std::atomic<bool>& stop) {
  const std::string& program = parts.program;
  StartResult r;
  const bool matched = wait_for_peers(parts, o, stop);
  if (stop.load()) {
    r.exit_code = kExitOk;
    return r;
  }
  if (!matched) {
    r.exit_code = kExitDds;
    return r;
  }
  r.origin = time_origin(o.start_at_ns);
  const auto h_ns = static_cast<std::int64_t>(std::llround(h * 1e9));
  const std::int64_t late_start = monotonic_ns() - r.origin.mono_t0;
  if (late_start > 0) {
    r.origin.first_tick = static_cast<long>(late_start / h_ns) + 1;
    std::cerr << program << ": matched " << static_cast<double>(late_start) * 1e-9
              << " s after --start-at; starting at tick " << r.origin.first_tick << "\n";
  }
  if (r.origin.first_tick > std::lround(o.duration / h)) {
    std::cerr << program << ": the run (" << o.duration << " s from --start-at) was over before "
              << "the DDS endpoints matched; no tick ran\n";
    r.exit_code = kExitFailure;
  }
  return r;
}

}  // namespace teleop::runtime
