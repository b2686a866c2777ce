#include "teleop/runtime/endpoint_runner.hpp"

#include <iostream>
#include <memory>

#include "endpoint_options.hpp"
#include "endpoint_start.hpp"
#include "endpoint_status.hpp"
#include "endpoint_summary.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_parts.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

// The parts, or null with the exit code after saying why: a DDS set-up failure (3), a log
// that cannot be opened or a scenario the factories refuse (1).
std::unique_ptr<EndpointParts> build_parts(const config::Scenario& s, const EndpointRunOptions& o,
                                           const std::shared_ptr<transport::Bus>& bus,
                                           int& exit_code) {
  const char* program = o.role == Role::kLeader ? "teleop-leader" : "teleop-follower";
  try {
    return std::make_unique<EndpointParts>(s, o, bus);
  } catch (const transport::DdsError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    exit_code = kExitDds;
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    exit_code = kExitFailure;
  }
  return nullptr;
}

}  // namespace

int run_endpoint(const config::Scenario& s, const EndpointRunOptions& o,
                 const std::shared_ptr<transport::Bus>& bus, const std::atomic<bool>& stop) {
  // Configuration time: everything is built and sized here.
  int exit_code = kExitOk;
  const std::unique_ptr<EndpointParts> parts = build_parts(s, o, bus, exit_code);
  if (!parts) return exit_code;
  // Wait for the channel, then fix the time origin.
  const StartResult start = wait_for_start(*parts, o, s.control_period, stop);
  if (!start.ready()) {
    parts->log->close();
    return start.exit_code;
  }
  EndpointLoop loop(*parts, s, o, start.origin, stop);
  StatusReporter status(*parts, o, loop.live());
  // Cyclone's receive threads stamp the arrival times and fill the mailbox: real-time, at
  // the loop's priority by default (--rx-priority), so that other processes' loops do not
  // delay them (docs/runtime.md; one below or one above the loop measured worse at 10
  // pairs). After matching: the threads name themselves only once running.
  const char* program = parts->program.c_str();
  const int rx_promoted = promote_dds_receive_threads(program, o.rx_priority, o.quiet);
  // After the helper threads started; what it obtained goes into <role>.json "realtime".
  RealtimeStatus rt = enter_realtime(program, o.rt_priority, o.quiet);
  rt.receive_threads_promoted = o.rx_priority > 0 ? rx_promoted : -1;

  loop.run();

  // Stop: tell the remote side, flush, summarize.
  loop.send_stopped();
  status.finish(loop);
  const bool log_ok = parts->log->close();
  // The link drops other pairs' samples before the protocol: its count is the protocol's.
  parts->protocol.set_count(RejectReason::kPair, parts->link->other_pair());
  return write_endpoint_summary(*parts, loop, s, o, {rt, status.failures(), log_ok});
}

}  // namespace teleop::runtime
