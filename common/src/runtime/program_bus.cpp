#include "teleop/runtime/program_bus.hpp"

#include <ctime>
#include <iostream>
#include <nlohmann/json.hpp>

#include "teleop/util/error.hpp"

namespace teleop::runtime {

std::unique_ptr<transport::Bus> make_program_bus(const char* program, const std::string& transport,
                                                 const std::string& security_dir, int domain,
                                                 int history_depth, const std::string& identity,
                                                 const std::vector<security::TopicAccess>& needed,
                                                 double run_end_s, security::Expiry* expiry) {
  transport::BusOptions bo(domain, history_depth);
  if (!security_dir.empty()) {
    const security::IdentityFiles f = security::identity_files(security_dir, identity);
    try {
      security::CheckOptions co;
      co.domain = domain;
      const security::Expiry e = security::check_identity(f, identity, needed, co);
      // A warning, not a refusal: the run works until then, and may be meant to be cut short.
      if (const std::string w = security::expiry_warning(e, run_end_s, "the run"); !w.empty())
        std::cerr << program << ": DDS Security: warning: " << w << "\n";
      if (expiry != nullptr) *expiry = e;
    } catch (const security::SecurityError& e) {
      throw Error(e.exit_code(), std::string("DDS Security: ") + e.what());
    }
    bo.security = {f.identity_ca,    f.identity_certificate, f.private_key,
                   f.permissions_ca, f.governance,           f.permissions};
  }
  std::unique_ptr<transport::Bus> bus = transport::make_bus(transport, bo);
  // Always, --quiet or not: the logs of a run say whether it was secured, and as whom (once
  // the participant exists with those credentials, not before).
  if (!security_dir.empty())
    std::cerr << program << ": DDS Security on, identity " << identity << " (" << security_dir
              << ")\n";
  return bus;
}

double run_end_s(std::int64_t start_at_ns, double duration) {
  const double start = start_at_ns > 0 ? static_cast<double>(start_at_ns) * 1e-9
                                       : static_cast<double>(std::time(nullptr));
  return start + duration;
}

nlohmann::json security_json(const std::string& identity) {
  if (identity.empty()) return nullptr;
  return {{"identity", identity}};
}

}  // namespace teleop::runtime
