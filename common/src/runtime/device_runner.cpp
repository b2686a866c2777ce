#include "device_runner.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "device_loop.hpp"
#include "device_summary.hpp"
#include "program_options.hpp"
#include "teleop/runtime/endpoint_device.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

// Whether the endpoint's ends matched within o.match_timeout (slices of 100 ms, so that
// `stop` is honoured at once).
bool wait_matched(transport::DeviceServerLink& link, const DeviceRunOptions& o,
                  const std::atomic<bool>& stop) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(std::llround(o.match_timeout * 1e3));
  bool matched = false;
  while (!matched && !stop.load() && std::chrono::steady_clock::now() < end)
    matched = link.wait_matched(std::chrono::milliseconds(100));
  return matched;
}

// Run time 0: --start-at's, or the next whole millisecond; a match after it starts at the
// next tick (first_tick), as the endpoints do (docs/runtime.md, "Start-up and time origin").
TimeOrigin device_origin(std::int64_t start_at_ns, double h) {
  TimeOrigin origin;
  if (start_at_ns > 0) {
    origin.real_t0 = start_at_ns;
    origin.mono_t0 = monotonic_from_realtime(start_at_ns);
  } else {
    origin.mono_t0 = (monotonic_ns() / 1'000'000 + 1) * 1'000'000;
    origin.real_t0 = realtime_ns() + (origin.mono_t0 - monotonic_ns());
  }
  const auto h_ns = static_cast<std::int64_t>(std::llround(h * 1e9));
  const std::int64_t late = monotonic_ns() - origin.mono_t0;
  if (late > 0) origin.first_tick = static_cast<long>(late / h_ns) + 1;
  return origin;
}

// The exit code of a start-up after which no tick runs (after saying why), or -1: run.
int start_problem(const DeviceParts& parts, const DeviceRunOptions& o, bool matched,
                  const std::atomic<bool>& stop, const TimeOrigin& origin, double h) {
  const std::string& program = parts.program;
  if (stop.load()) return kExitOk;
  if (!matched) {
    std::cerr << program << ": no DDS peer within " << o.match_timeout
              << " s: " << parts.state_topic << " has no reader or " << parts.command_topic
              << " no writer (is teleop-" << parts.role_name
              << " running with --device external, for the same pair, on the same domain "
                 "and DDS configuration?)\n";
    return kExitDds;
  }
  if (origin.first_tick > 0)
    std::cerr << program << ": matched after --start-at; starting at tick " << origin.first_tick
              << "\n";
  if (origin.first_tick > std::lround(o.duration / h)) {
    std::cerr << program << ": the run (" << o.duration
              << " s from --start-at) was over before the endpoint matched; no tick ran\n";
    return kExitFailure;
  }
  return -1;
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
  const std::string pki = security_dir(po.security, s.security.dir);
  const std::string identity = security::device_identity(role, o.pair);
  const std::shared_ptr<transport::Bus> bus =
      make_program_bus(program, po.transport, pki, po.domain, s.runtime.history_depth, identity,
                       security::device_access(role, o.pair, s.device.ros_namespace),
                       run_end_s(po.start_at_ns, po.duration));
  if (!pki.empty()) o.security_identity = identity;
  return run_device(
      s, o, transport::make_device_server_link(bus, device_boundary(s, o.role, o.pair)), stop);
}

}  // namespace

int run_device(const config::Scenario& s, const DeviceRunOptions& o,
               std::unique_ptr<transport::DeviceServerLink> link, const std::atomic<bool>& stop) {
  DeviceParts parts(s, o, std::move(link));
  if (!o.quiet)
    std::cerr << parts.program << ": " << parts.role_name << " device, waiting for the endpoint on "
              << parts.command_topic << "\n";
  const bool matched = wait_matched(*parts.link, o, stop);
  const TimeOrigin origin = device_origin(o.start_at_ns, s.control_period);
  if (const int rc = start_problem(parts, o, matched, stop, origin, s.control_period); rc >= 0) {
    parts.log->close();
    return rc;
  }
  DeviceLoop loop(parts, s, o, origin, stop);
  const int rx_promoted =
      promote_dds_receive_threads(parts.program.c_str(), o.rx_priority, o.quiet);
  RealtimeStatus rt = enter_realtime(parts.program.c_str(), o.rt_priority, o.quiet);
  rt.receive_threads_promoted = o.rx_priority > 0 ? rx_promoted : -1;
  loop.run();
  loop.finish();
  const bool log_ok = parts.log->close();
  return write_device_summary(parts, loop, s, o, rt, log_ok);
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
