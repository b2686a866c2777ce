#pragma once

// The one error type of the project (docs/usage.md, "Exit codes"; docs/architecture.md,
// "Errors"). Every error a library function throws at configuration or set-up time derives
// from teleop::Error, which carries the process exit code it maps to; only the programs'
// mains (run_main, common/src/runtime/run_main.hpp) print it, as one line "<program>: <what()>"
// (one such line per line of what(): a run that failed for several faults names each on a
// line of its own), and exit with exit_code(). Nothing in a control tick throws; a run's
// faults are thrown after its loop (docs/runtime.md, "Faults and outputs").
//
//   teleop::Error                 exit_code() as constructed
//   ├── teleop::InputError        2  bad input: a command line, a configuration, a parameter a
//   │   │                            constructor refuses, an input file missing or malformed
//   │   ├── config::ConfigError      the JSON path and the expected form
//   │   └── model::UrdfError         the URDF element
//   ├── teleop::RunError          1  the run failed: an output that cannot be written, ...
//   │   ├── mcap::McapError          the file or the byte offset
//   │   └── io::RunLogError          a run log missing or malformed: the file, the line
//   ├── transport::DdsError       3  DDS set-up failure (transport/dds_error.hpp)
//   └── security::SecurityError   3  a credential problem (security/pki.hpp)

#include <stdexcept>
#include <string>

#include "teleop/util/exit_codes.hpp"

namespace teleop {

/// The base of every error of the project: what() is the message (without the program's
/// name), exit_code() the process exit code it maps to (util/exit_codes.hpp).
class Error : public std::runtime_error {
 public:
  Error(int exit_code, const std::string& message)
      : std::runtime_error(message), exit_code_(exit_code) {}
  int exit_code() const noexcept { return exit_code_; }

 private:
  int exit_code_;
};

/// Bad input (kExitUsage): what() names the field, option, file or parameter and the
/// expected form.
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(kExitUsage, message) {}
};

/// A run that failed (kExitFailure): an output that cannot be written, a read error.
class RunError : public Error {
 public:
  explicit RunError(const std::string& message) : Error(kExitFailure, message) {}
};

}  // namespace teleop
