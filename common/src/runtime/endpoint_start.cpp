#include "endpoint_start.hpp"

#include <iostream>
#include <sstream>

#include "loop_start.hpp"
#include "teleop/transport/dds_error.hpp"

namespace teleop::runtime {
namespace {

// The channel's endpoints and, with the device external, the device's, within
// o.match_timeout of now; false when stopped. DdsError naming the topics of what did not
// match.
bool wait_for_peers(EndpointParts& parts, const EndpointRunOptions& o,
                    const std::atomic<bool>& stop) {
  const std::string& program = parts.program;
  const auto match_end = match_deadline(o.match_timeout);
  if (!o.quiet) std::cerr << program << ": waiting for the channel's DDS endpoints\n";
  if (!wait_matched(*parts.link, match_end, stop)) {
    if (stop.load()) return false;
    std::ostringstream what;
    what << "no DDS peer within " << o.match_timeout << " s: " << parts.out_topic
         << " has no reader or " << parts.in_topic
         << " no writer (is teleop-channel running on the same domain with the same "
            "DDS configuration? Cyclone and Fast DDS programs need the matching "
            "CYCLONEDDS_URI and TELEOP_FASTDDS_PROFILES)";
    throw transport::DdsError(what.str());
  }
  if (!parts.device) return true;
  if (!o.quiet) std::cerr << program << ": waiting for the device on " << parts.state_topic << "\n";
  if (!wait_matched(*parts.device, match_end, stop)) {
    if (stop.load()) return false;
    std::ostringstream what;
    what << "no device within " << o.match_timeout << " s: " << parts.state_topic
         << " has no writer or the commands no reader (is "
         << "teleop-device, or the driver, running for the " << parts.role_name << " of pair "
         << o.pair << " on the same domain, namespace " << parts.boundary.ros_namespace << "?)";
    throw transport::DdsError(what.str());
  }
  return true;
}

}  // namespace

std::optional<TimeOrigin> wait_for_start(EndpointParts& parts, const EndpointRunOptions& o,
                                         double h, const std::atomic<bool>& stop) {
  if (!wait_for_peers(parts, o, stop) || stop.load()) return std::nullopt;
  return start_origin(parts.program, o.start_at_ns, h, o.duration, "the DDS endpoints");
}

}  // namespace teleop::runtime
