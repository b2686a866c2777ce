#pragma once

// The transports by name (docs/transport.md, "How to choose"): "cyclonedds" (make_dds_bus,
// always built) and "fastdds" (make_fastdds_bus, built with TELEOP_WITH_FASTDDS). Both put the same
// types, topics, partitions, keys and QoS on the wire, so that each of the three programs may use
// either and still talk to the others. No DDS header here.

#include <memory>
#include <string>
#include <vector>

#include "teleop/transport/bus_options.hpp"
#include "teleop/transport/dds_error.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::transport {

inline constexpr const char* kCycloneDds = "cyclonedds";
inline constexpr const char* kFastDds = "fastdds";

/// Every transport name a program accepts (--transport), whether built in or not.
std::vector<std::string> transport_names();
/// Whether this build has the transport (fastdds: TELEOP_WITH_FASTDDS).
bool transport_built(const std::string& name);

/// The environment variable that names the Fast DDS XML profile file the programs load
/// (config/dds/fastdds-loopback.xml, a copy of config/dds/fastdds-lan.xml).
inline constexpr const char* kFastDdsProfilesEnv = "TELEOP_FASTDDS_PROFILES";
/// The participant profile the programs use from that file.
inline constexpr const char* kFastDdsParticipantProfile = "teleop";

/// The configuration file a transport reads ($CYCLONEDDS_URI, $TELEOP_FASTDDS_PROFILES), or
/// "" when unset.
std::string transport_config(const std::string& name);

/// Why the transport would run on a configuration the project did not choose, or "" when it
/// will not: Cyclone without CYCLONEDDS_URI (its defaults use the external interface); Fast
/// DDS without TELEOP_FASTDDS_PROFILES, or with FASTRTPS_DEFAULT_PROFILES_FILE set, or with a
/// DEFAULT_FASTRTPS_PROFILES.xml in the working directory (Fast DDS would load those on its
/// own, silently). The programs refuse to start then (exit 2).
std::string transport_environment_problem(const std::string& name);

/// A participant of the named transport on opts.domain_id. Throws DdsError for a name that
/// is unknown or not built, and for any set-up failure of the transport.
std::unique_ptr<Bus> make_bus(const std::string& name, const BusOptions& opts);

/// The Fast DDS participant (fastdds_bus.cpp), from the profile kFastDdsParticipantProfile of
/// the file $TELEOP_FASTDDS_PROFILES. Throws DdsError (also when not built).
std::unique_ptr<Bus> make_fastdds_bus(const BusOptions& opts);

}  // namespace teleop::transport
