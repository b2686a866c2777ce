#pragma once
// What run_main (common/src/runtime/run_main.hpp) makes of a library run called in a test
// (runtime::run_endpoint, runtime::run_device): the exit code and the message it would print,
// without a program around it. Safe on a thread of the test: nothing escapes.

#include <exception>
#include <string>

#include "teleop/util/error.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::testing {

struct RunOutcome {
  int exit_code = kExitOk;  // 0 when the call returned
  std::string error;        // what() of what it threw, "" when it returned
};

/// Calls f(): exit code 0 when it returns, a teleop::Error's exit_code() when it throws one,
/// kExitFailure for any other exception (as run_main maps them).
template <class F>
RunOutcome run_outcome(F&& f) {
  RunOutcome r;
  try {
    f();
  } catch (const Error& e) {
    r.exit_code = e.exit_code();
    r.error = e.what();
  } catch (const std::exception& e) {
    r.exit_code = kExitFailure;
    r.error = e.what();
  }
  return r;
}

}  // namespace teleop::testing
