#include "teleop/runtime/endpoint_runner.hpp"

#include <iostream>
#include <memory>

#include "endpoint_options.hpp"
#include "endpoint_start.hpp"
#include "endpoint_status.hpp"
#include "endpoint_summary.hpp"
#include "program_options.hpp"
#include "teleop/runtime/endpoint_loop.hpp"
#include "teleop/runtime/endpoint_parts.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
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

int endpoint_main(int argc, char** argv, control::Role role) {
  const bool is_leader = role == Role::kLeader;
  const std::string program = is_leader ? "teleop-leader" : "teleop-follower";
  CLI::App app(is_leader ? "teleop-leader: the simulated haptic device, operator model and leader "
                           "controller at 1/h Hz over DDS"
                         : "teleop-follower: the simulated robot, environment, force sensor and "
                           "follower controller at 1/h Hz over DDS",
               program);
  ProgramOptions po;
  add_program_options(app, po, false);
  std::string device;  // "" = the scenario's device.leader / device.follower
  add_device_option(app, device, role);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  const std::atomic<bool>& stop = install_stop_signals();
  config::Scenario s;
  if (!set_up_program(program.c_str(), po, s)) return kExitUsage;
  apply_device_option(s, role, device);
  if (!check_transport(program.c_str(), po.transport)) return kExitUsage;
  const std::uint32_t pair = po.pairs.front();
  const std::string pki = security_dir(po.security, s.security.dir);
  const std::string identity =
      is_leader ? security::leader_identity(pair) : security::follower_identity(pair);
  security::Expiry expiry;
  std::shared_ptr<transport::Bus> bus = make_program_bus(
      program.c_str(), po.transport, pki, po.domain, s.runtime.history_depth, identity,
      is_leader ? security::leader_access(pair) : security::follower_access(pair),
      run_end_s(po.start_at_ns, po.duration), &expiry);
  if (!bus) return kExitDds;
  EndpointRunOptions o;
  if (!pki.empty()) o.security_identity = identity;
  // Cyclone DDS 0.10 ends the matches when credentials expire; Fast DDS 2.9 checks them only
  // in the handshake and keeps the matches (both measured, docs/security.md, "Lifetime and
  // rotation"): there a loss after the expiry has another cause.
  if (po.transport == transport::kCycloneDds) {
    o.credentials_not_after_s = expiry.not_after_s;
    o.credentials_file = expiry.file;
  }
  o.role = role;
  o.pair = po.pairs.front();
  o.start_at_ns = po.start_at_ns;
  o.duration = po.duration;
  o.out_dir = po.out;
  o.match_timeout = po.match_timeout;
  o.quiet = po.quiet;
  o.rt_priority = po.rt_priority;
  o.rx_priority = receive_priority(po.rt_priority, po.rx_priority);
  o.spin_us = po.spin_us;
  o.transport = po.transport;
  try {
    return run_endpoint(s, o, bus, stop);
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace teleop::runtime
