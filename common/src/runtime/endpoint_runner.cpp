#include "teleop/runtime/endpoint_runner.hpp"

#include <memory>

#include "endpoint_options.hpp"
#include "endpoint_start.hpp"
#include "endpoint_status.hpp"
#include "endpoint_summary.hpp"
#include "loop_start.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_parts.hpp"
#include "teleop/transport/transport_factory.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {
namespace {

// The parts: transport::DdsError (exit 3) for a DDS set-up failure, RunError (exit 1) with
// the same message for anything else (a log that cannot be opened, a scenario the factories
// refuse).
std::unique_ptr<EndpointParts> build_parts(const config::Scenario& s, const EndpointRunOptions& o,
                                           const std::shared_ptr<transport::Bus>& bus) {
  try {
    return std::make_unique<EndpointParts>(s, o, bus);
  } catch (const transport::DdsError&) {
    throw;
  } catch (const std::exception& e) {
    throw RunError(e.what());
  }
}

}  // namespace

void run_endpoint(const config::Scenario& s, const EndpointRunOptions& o,
                  const std::shared_ptr<transport::Bus>& bus, const std::atomic<bool>& stop) {
  // Configuration time: everything is built and sized here.
  const std::unique_ptr<EndpointParts> parts = build_parts(s, o, bus);
  // Wait for the channel, then fix the time origin (the log closes with the parts).
  const std::optional<TimeOrigin> origin = wait_for_start(*parts, o, s.control_period, stop);
  if (!origin) return;
  EndpointLoop loop(*parts, s, o, *origin, stop);
  StatusReporter status(*parts, o, loop.live());
  // Cyclone's receive threads stamp the arrival times and fill the mailbox: real-time, at
  // the loop's priority by default (--rx-priority), so that other processes' loops do not
  // delay them (docs/runtime.md; one below or one above the loop measured worse at 10
  // pairs). After the helper threads started; what it obtained goes into <role>.json.
  const RealtimeStatus rt = enter_loop_realtime(parts->program, o);

  loop.run();

  // Stop: tell the remote side, flush, summarize.
  loop.send_stopped();
  status.finish(loop);
  const bool log_ok = parts->log->close();
  // The link drops other pairs' samples before the protocol: its count is the protocol's.
  parts->protocol.set_count(RejectReason::kPair, parts->link->other_pair());
  write_endpoint_summary(*parts, loop, s, o, {rt, status.failures(), log_ok});
}

}  // namespace teleop::runtime
