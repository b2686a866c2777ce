#pragma once

// The main of every program (teleop-leader, teleop-follower, teleop-channel and `teleop`): the
// command line, and every error mapped to its exit code and one line on stderr
// (docs/usage.md, "Exit codes"; docs/architecture.md, "Errors"). A private header of the
// runtime layer (CLI11 is build-only): the programs link teleop::runtime_private for it. The
// library never prints an error, it throws a teleop::Error (util/error.hpp).

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace teleop::runtime {

/// What a program does once its command line parsed: returns the exit code
/// (util/exit_codes.hpp), or throws.
using Action = std::function<int()>;

/// Registers a program's options (and subcommands) on `app` and returns its action.
using Setup = std::function<Action(CLI::App& app)>;

/// The whole main of a program. Builds the CLI::App named `program`, lets `setup` register the
/// options, parses argv and runs the action, returning its exit code. --help prints the help
/// on stdout and returns 0; a command line CLI11 refuses prints CLI11's message on stderr and
/// returns 2. An exception out of setup or the action is printed as the line
/// "<name>: <what()>" on stderr, with <name> = command_name(app) (a what() of several lines,
/// the faults of one run, as one such line each), and returns its exit code:
/// teleop::Error's exit_code(), kExitFailure for any other std::exception.
int run_main(const std::string& program, int argc, char** argv, const std::string& description,
             const Setup& setup);

/// The name a program's messages start with: app's name followed by the subcommands parsed,
/// e.g. "teleop sweep merge".
std::string command_name(const CLI::App& app);

}  // namespace teleop::runtime
