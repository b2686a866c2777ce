#include "teleop/transport/transport_factory.hpp"

#include <cstdlib>
#include <filesystem>

#include "teleop/transport/dds_state_link.hpp"  // make_dds_bus

namespace teleop::transport {
namespace {

std::string env_or_empty(const char* name) {
  const char* v = std::getenv(name);
  return v == nullptr ? std::string() : std::string(v);
}

}  // namespace

std::vector<std::string> transport_names() { return {kCycloneDds, kFastDds}; }

bool transport_built(const std::string& name) {
  if (name == kCycloneDds) return true;
#ifdef TELEOP_HAVE_FASTDDS
  if (name == kFastDds) return true;
#endif
  return false;
}

std::string transport_config(const std::string& name) {
  if (name == kCycloneDds) return env_or_empty("CYCLONEDDS_URI");
  if (name == kFastDds) return env_or_empty(kFastDdsProfilesEnv);
  return {};
}

std::string transport_environment_problem(const std::string& name) {
  if (name == kCycloneDds) {
    if (transport_config(name).empty())
      return "CYCLONEDDS_URI is not set; refusing to run on Cyclone DDS's default "
             "configuration (it uses the machine's external interface). Set it, e.g. "
             "export CYCLONEDDS_URI=file://$PWD/config/dds/loopback.xml (one machine) or "
             "a copy of config/dds/lan.xml (separate machines)";
    return {};
  }
  if (name == kFastDds) {
    // Fast DDS reads these by itself on its first profile load, in addition to ours.
    if (!env_or_empty("FASTRTPS_DEFAULT_PROFILES_FILE").empty())
      return "FASTRTPS_DEFAULT_PROFILES_FILE is set (" +
             env_or_empty("FASTRTPS_DEFAULT_PROFILES_FILE") +
             "); Fast DDS would load it besides the project's profile: unset it and name the "
             "profile file in " +
             std::string(kFastDdsProfilesEnv);
    std::error_code ec;
    if (std::filesystem::exists("DEFAULT_FASTRTPS_PROFILES.xml", ec))
      return "DEFAULT_FASTRTPS_PROFILES.xml in the working directory " +
             std::filesystem::current_path(ec).string() +
             "; Fast DDS would load it besides the project's profile: run elsewhere or "
             "remove it";
    const std::string f = transport_config(name);
    if (f.empty())
      return std::string(kFastDdsProfilesEnv) +
             " is not set; refusing to run on Fast DDS's default configuration (shared "
             "memory, multicast discovery, every interface). Set it, e.g. export " +
             kFastDdsProfilesEnv +
             "=$PWD/config/dds/fastdds-loopback.xml (one machine) or a "
             "copy of config/dds/fastdds-lan.xml (separate machines)";
    if (!std::filesystem::is_regular_file(f, ec))
      return std::string(kFastDdsProfilesEnv) + "=" + f + ": no such file";
    return {};
  }
  return "unknown transport '" + name + "' (cyclonedds or fastdds)";
}

std::unique_ptr<Bus> make_bus(const std::string& name, const BusOptions& opts) {
  if (name == kCycloneDds) return make_dds_bus(opts);
  if (name == kFastDds) return make_fastdds_bus(opts);
  throw DdsError("unknown transport '" + name + "' (cyclonedds or fastdds)");
}

#ifndef TELEOP_HAVE_FASTDDS
std::unique_ptr<Bus> make_fastdds_bus(const BusOptions&) {
  throw DdsError("this build has no Fast DDS transport (configure with -DTELEOP_WITH_FASTDDS=ON)");
}
#endif

}  // namespace teleop::transport
