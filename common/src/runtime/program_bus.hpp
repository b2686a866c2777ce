#pragma once

// The DDS participant of a program, plain or with DDS Security (docs/security.md, "How the
// programs use it"): the credentials are checked before the participant is created, so a bad
// one is reported in plain words instead of Cyclone's bare refusal.

#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "teleop/security/pki.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace teleop::runtime {

/// make_bus(transport) on `domain` (transport_factory.hpp); with a non-empty security_dir, with the
/// credentials of `identity` from it, after security::check_identity confirmed they are valid now
/// and allow `needed` on this domain. Never returns null: throws transport::DdsError (exit 3)
/// when the participant cannot be made, a teleop::Error "DDS Security: <file>: <reason>" with
/// the SecurityError's exit code (3) for credentials. `program` names the progress lines it
/// prints: "<program>: DDS Security on, identity ID (DIR)" and, for credentials that expire
/// before run_end_s (Unix s, the run's end as far as the program knows it; 0: not checked), a
/// warning. `expiry`, if given, receives when they expire (unchanged without security).
std::unique_ptr<transport::Bus> make_program_bus(const char* program, const std::string& transport,
                                                 const std::string& security_dir, int domain,
                                                 int history_depth, const std::string& identity,
                                                 const std::vector<security::TopicAccess>& needed,
                                                 double run_end_s = 0,
                                                 security::Expiry* expiry = nullptr);

/// The end of a run (Unix s) of `duration` s from start_at_ns (CLOCK_REALTIME epoch ns), or from
/// now if 0 (the run starts once the peers match: not earlier).
double run_end_s(std::int64_t start_at_ns, double duration);

/// <role>.json "security": {"identity": ID} for a bus made with DDS Security as ID, null for
/// "" (a plain bus). teleop merge copies each program's into summary.json runtime.security.
nlohmann::json security_json(const std::string& identity);

/// --security DIR if given, else the scenario's security.dir ("" = no security).
inline std::string security_dir(const std::string& option, const std::string& config_dir) {
  return option.empty() ? config_dir : option;
}

}  // namespace teleop::runtime
