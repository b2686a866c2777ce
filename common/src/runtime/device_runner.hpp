#pragma once

// teleop-device (docs/devices.md, "teleop-device"): the project's simulated devices over the
// device boundary, what a real driver replaces. Private to the programs: the command line is
// CLI11's (device/main.cpp runs it under tools::run_main).
//   teleop-device --role leader|follower [--config] FILE --domain N --out DIR [--pair ID]
//                 [--start-at EPOCH_NS] [--duration S] [--transport T] [--security DIR] ...

#include <CLI/CLI.hpp>
#include <atomic>
#include <functional>
#include <memory>

#include "device_parts.hpp"

namespace teleop::runtime {

/// Runs one device until the duration is over or `stop` is set: builds its parts over `link`,
/// waits until the endpoint matched (o.match_timeout), runs the loop (DeviceLoop), writes the
/// CSV and <role>-device.json. Returns when the run is done or was stopped by a signal. A run
/// that failed throws (util/error.hpp): transport::DdsError (exit 3) when no endpoint matched
/// (naming the topics), RunError (exit 1) when the run was over before it matched, or after
/// the summary for the plant diverged, log or summary I/O, never a valid command; the parts'
/// own errors (teleop::Error: its exit code) for parts that cannot be built.
void run_device(const config::Scenario& s, const DeviceRunOptions& o,
                std::unique_ptr<transport::DeviceServerLink> link, const std::atomic<bool>& stop);

/// The program's options on `app` (tools::Setup): the endpoints' (program_options.hpp), the
/// scenario also as the first positional argument, and --role. Returns its action.
std::function<int()> device_program(CLI::App& app);

}  // namespace teleop::runtime
