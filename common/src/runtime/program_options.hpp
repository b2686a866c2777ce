#pragma once

// The command line the three programs share (CLI11): private to the runtime layer, so that
// no installed header includes CLI11 (docs/architecture.md, "Installing").

#include <CLI/CLI.hpp>

#include "teleop/runtime/program.hpp"

namespace teleop::runtime {

/// Registers the common options on app. multi_pair: --pair may repeat (the channel).
void add_program_options(CLI::App& app, ProgramOptions& o, bool multi_pair);

}  // namespace teleop::runtime
