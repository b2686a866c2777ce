#pragma once

// One endpoint driven tick by tick on the test's thread, over a bus of the test's (usually
// the in-memory one, memory_bus.hpp): its parts and its loop as run_endpoint builds them,
// with a time origin of now and no sleeping. Each tick() is woken at its own deadline (no
// lateness), so the run time advances by h per call however fast the test runs.

#include <atomic>
#include <memory>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_parts.hpp"
#include "teleop/runtime/program.hpp"

namespace teleop::testing {

/// Options of an in-process endpoint: run time 0 at t0_real (CLOCK_REALTIME ns, shared by
/// the two sides as with --start-at), no real-time set-up, quiet.
inline runtime::EndpointRunOptions ticked_options(control::Role role, const std::string& out_dir,
                                                  std::int64_t t0_real, double duration) {
  runtime::EndpointRunOptions o;
  o.role = role;
  o.start_at_ns = t0_real;
  o.duration = duration;
  o.out_dir = out_dir;
  o.quiet = true;
  o.rt_priority = 0;
  o.rx_priority = 0;
  return o;
}

/// The time origin both sides of a test share: run time 0 is now.
struct SharedOrigin {
  runtime::TimeOrigin origin{runtime::monotonic_ns(), runtime::realtime_ns(), 0};
};

struct TickedEndpoint {
  TickedEndpoint(const config::Scenario& s, control::Role role, const std::string& out_dir,
                 const std::shared_ptr<transport::Bus>& bus, const runtime::TimeOrigin& origin,
                 double duration)
      : options(ticked_options(role, out_dir, origin.real_t0, duration)),
        parts(s, options, bus),
        loop(parts, s, options, origin, stop) {}

  /// One control period; false when the run ended at it (last tick, divergence, stop).
  bool tick() noexcept { return loop.tick(loop.deadline()); }

  runtime::EndpointRunOptions options;
  std::atomic<bool> stop{false};
  runtime::EndpointParts parts;
  runtime::EndpointLoop loop;
};

}  // namespace teleop::testing
