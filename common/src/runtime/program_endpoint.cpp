// teleop-leader's and teleop-follower's program (docs/runtime.md, "Code map"): the command
// line on run_main, the start-up (set_up_program, check_transport), the participant
// (make_program_bus) and the options of run_endpoint (endpoint_runner.cpp), which runs the
// endpoint from there. Every error is thrown and printed once, by run_main.
#include <atomic>
#include <memory>
#include <string>

#include "endpoint_options.hpp"
#include "loop_start.hpp"
#include "program_options.hpp"
#include "run_main.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

const char* program_name(Role role) {
  return role == Role::kLeader ? "teleop-leader" : "teleop-follower";
}

const char* description(Role role) {
  return role == Role::kLeader
             ? "teleop-leader: the simulated haptic device, operator model and leader "
               "controller at 1/h Hz over DDS"
             : "teleop-follower: the simulated robot, environment, force sensor and "
               "follower controller at 1/h Hz over DDS";
}

// After the command line: the start-up, the participant with this endpoint's identity, the run.
int run_program(ProgramOptions& po, Role role, const std::string& device) {
  const bool is_leader = role == Role::kLeader;
  const char* program = program_name(role);
  const std::atomic<bool>& stop = install_stop_signals();
  config::Scenario s;
  set_up_program(po, s);
  apply_device_option(s, role, device);
  check_transport(program, po.transport);
  const std::uint32_t pair = po.pairs.front();
  const std::string pki = security_dir(po.security, s.security.dir);
  const std::string identity =
      is_leader ? security::leader_identity(pair) : security::follower_identity(pair);
  security::Expiry expiry;
  const std::shared_ptr<transport::Bus> bus =
      make_program_bus(program, po.transport, pki, po.domain, s.runtime.history_depth, identity,
                       is_leader ? security::leader_access(pair, s.device.ros_namespace)
                                 : security::follower_access(pair, s.device.ros_namespace),
                       run_end_s(po.start_at_ns, po.duration), &expiry);
  EndpointRunOptions o;
  o.role = role;
  copy_loop_options(po, o);
  if (!pki.empty()) o.security_identity = identity;
  // Cyclone DDS 0.10 ends the matches when credentials expire; Fast DDS 2.9 checks them only
  // in the handshake and keeps the matches (both measured, docs/security.md, "Lifetime and
  // rotation"): there a loss after the expiry has another cause.
  if (po.transport == transport::kCycloneDds) {
    o.credentials_not_after_s = expiry.not_after_s;
    o.credentials_file = expiry.file;
  }
  run_endpoint(s, o, bus, stop);
  return kExitOk;
}

}  // namespace

int endpoint_main(int argc, char** argv, Role role) {
  auto po = std::make_shared<ProgramOptions>();
  auto device = std::make_shared<std::string>();  // "": the scenario's device.<role>
  return run_main(program_name(role), argc, argv, description(role),
                  [po, device, role](CLI::App& app) -> Action {
                    add_program_options(app, *po, false);
                    add_device_option(app, *device, role);
                    return [po, device, role] { return run_program(*po, role, *device); };
                  });
}

}  // namespace teleop::runtime
