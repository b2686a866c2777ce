#pragma once

// The transports' one error (docs/usage.md, "Exit codes"): what make_bus and every
// transport's set-up throw, whichever transport is behind it. No DDS header here.

#include <string>

#include "teleop/util/error.hpp"

namespace teleop::transport {

/// DDS set-up failure: an unknown or not-built transport, a participant, topic, reader or
/// writer that cannot be created. The programs exit with kExitDds (3).
class DdsError : public Error {
 public:
  explicit DdsError(const std::string& message) : Error(kExitDds, message) {}
};

}  // namespace teleop::transport
