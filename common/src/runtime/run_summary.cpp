#include "run_summary.hpp"

#include <fstream>

#include "teleop/runtime/program_bus.hpp"
#include "teleop/transport/transport_factory.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {

nlohmann::json percentiles_us(const LatencyHistogram& h, bool p999) {
  nlohmann::json j{{"p50", h.percentile_us(0.5)}, {"p99", h.percentile_us(0.99)}};
  if (p999) j["p999"] = h.percentile_us(0.999);
  j["max"] = h.max_us();
  j["count"] = h.count();
  return j;
}

// role, transport, transport_config, security, pair.
nlohmann::json run_identity_json(const char* role_name, const LoopRunOptions& o) {
  return {{"role", role_name},
          {"transport", o.transport},
          {"transport_config", transport::transport_config(o.transport)},
          {"security", security_json(o.security_identity)},
          {"pair", o.pair}};
}

bool write_json_file(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  out.close();
  return static_cast<bool>(out);
}

std::ostream& RunFaults::add() {
  if (count_++ > 0) lines_ << '\n';
  return lines_;
}

void RunFaults::throw_if_any() const {
  if (count_ > 0) throw RunError(lines_.str());
}

}  // namespace teleop::runtime
