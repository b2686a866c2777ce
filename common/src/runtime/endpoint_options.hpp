#pragma once

// The endpoint's own command-line option (docs/runtime.md): --device internal|external.
// Private to the runtime layer like program_options.hpp (CLI11).

#include <CLI/CLI.hpp>
#include <string>

#include "teleop/config/scenario.hpp"

namespace teleop::runtime {

/// Registers --device on app: "internal" or "external" (CLI11 refuses anything else, exit 2
/// naming the option); `device` stays "" when the option is not given.
void add_device_option(CLI::App& app, std::string& device, control::Role role);

/// --device over the scenario: device.leader / device.follower of this side, when given.
void apply_device_option(config::Scenario& s, control::Role role, const std::string& device);

}  // namespace teleop::runtime
