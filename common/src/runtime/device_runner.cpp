#include "device_runner.hpp"

#include <iostream>
#include <memory>
#include <sstream>

#include "device_loop.hpp"
#include "device_summary.hpp"
#include "loop_start.hpp"
#include "program_options.hpp"
#include "teleop/runtime/endpoint_device.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/transport/dds_error.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

// Until the endpoint's ends matched (o.match_timeout): false when stopped first, DdsError
// (exit 3) naming the topics when they did not match in time.
bool wait_for_endpoint(const DeviceParts& parts, const DeviceRunOptions& o,
                       const std::atomic<bool>& stop) {
  if (!o.quiet)
    std::cerr << parts.program << ": " << parts.role_name << " device, waiting for the endpoint on "
              << parts.command_topic << "\n";
  const bool matched = wait_matched(*parts.link, match_deadline(o.match_timeout), stop);
  if (stop.load()) return false;
  if (!matched) {
    std::ostringstream what;
    what << "no DDS peer within " << o.match_timeout << " s: " << parts.state_topic
         << " has no reader or " << parts.command_topic << " no writer (is teleop-"
         << parts.role_name
         << " running with --device external, for the same pair, on the same domain "
            "and DDS configuration?)";
    throw transport::DdsError(what.str());
  }
  return true;
}

// What the command line gave, turned into a run.
int run_program(ProgramOptions& po, const std::string& role, const std::string& config_arg) {
  const char* program = "teleop-device";
  if (!config_arg.empty() && !po.config.empty() && config_arg != po.config)
    throw InputError("the scenario given twice (" + config_arg + " and --config " + po.config +
                     "): give it once");
  if (!config_arg.empty()) po.config = config_arg;
  if (po.config.empty())
    throw InputError("the scenario is required: teleop-device [--config] FILE");
  const std::atomic<bool>& stop = install_stop_signals();
  config::Scenario s;
  set_up_program(po, s);
  check_transport(program, po.transport);
  DeviceRunOptions o;
  o.role = role == "leader" ? Role::kLeader : Role::kFollower;
  copy_loop_options(po, o);
  const std::string pki = security_dir(po.security, s.security.dir);
  const std::string identity = security::device_identity(role, o.pair);
  const std::shared_ptr<transport::Bus> bus =
      make_program_bus(program, po.transport, pki, po.domain, s.runtime.history_depth, identity,
                       security::device_access(role, o.pair, s.device.ros_namespace),
                       run_end_s(po.start_at_ns, po.duration));
  if (!pki.empty()) o.security_identity = identity;
  run_device(s, o, transport::make_device_server_link(bus, device_boundary(s, o.role, o.pair)),
             stop);
  return kExitOk;
}

}  // namespace

void run_device(const config::Scenario& s, const DeviceRunOptions& o,
                std::unique_ptr<transport::DeviceServerLink> link, const std::atomic<bool>& stop) {
  DeviceParts parts(s, o, std::move(link));
  if (!wait_for_endpoint(parts, o, stop)) return;  // the log closes with the parts
  const TimeOrigin origin =
      start_origin(parts.program, o.start_at_ns, s.control_period, o.duration, "the endpoint");
  DeviceLoop loop(parts, s, o, origin, stop);
  const RealtimeStatus rt = enter_loop_realtime(parts.program, o);
  loop.run();
  loop.finish();
  const bool log_ok = parts.log->close();
  write_device_summary(parts, loop, s, o, rt, log_ok);
}

std::function<int()> device_program(CLI::App& app) {
  auto po = std::make_shared<ProgramOptions>();
  auto role = std::make_shared<std::string>();
  auto config_arg = std::make_shared<std::string>();
  add_program_options(app, *po, false);
  app.get_option("--config")->required(false);
  app.add_option("config_file", *config_arg, "scenario JSON (or --config FILE)")
      ->type_name("CONFIG");
  app.add_option("--role", *role, "the side whose device this is: leader or follower")
      ->required()
      ->check(CLI::IsMember({"leader", "follower"}));
  return [po, role, config_arg] { return run_program(*po, *role, *config_arg); };
}

}  // namespace teleop::runtime
