#include "sweep_table.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "exact_boundary.hpp"
#include "sweep_verdict.hpp"
#include "teleop/config/registry.hpp"
#include "teleop/util/error.hpp"

namespace teleop::tools::sweep {
namespace {

constexpr const char* kMetricColumns =
    "verdict,reason,growth,t_end,rms_track,rms_dtrack,max_abs_eE,final_eE,rms_eE,E_follower,"
    "E_leader,max_Fe,thm1_bound,thm1_holds,exact_round_trip";

/// %.9g; NaN is an empty cell (gnuplot's missing value).
std::string num(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::string no_commas(std::string s) {
  for (char& c : s)
    if (c == ',' || c == '\n' || c == '\r' || c == '"') c = ';';
  return s;
}

std::string point_prefix(const Point& p) {
  std::string row = std::to_string(p.index) + "," + p.controller;
  for (const nlohmann::json* v : p.values) row += "," + value_text(*v);
  return row;
}

std::string result_cells(const config::Scenario& s, const std::string& type,
                         const sim::SimulationResult& r, const Verdict& v) {
  const sim::Metrics& m = r.metrics;
  const double nan = std::nan("");
  std::string why_not;
  const auto exact = exact_case(s, type, why_not);
  std::string row = v.verdict + "," + no_commas(v.reason) + "," + num(v.growth) + "," +
                    num(static_cast<double>(r.ticks) * s.control_period);
  for (double x :
       {m.has_tracking_error() ? m.rms_tracking_error : nan,
        m.has_tracking_error() ? m.rms_delayed_tracking_error : nan, m.max_abs_energy_error,
        m.final_energy_error, m.rms_energy_error, m.final_follower_energy, m.final_leader_energy,
        m.max_contact_force, r.forward.bound})
    row += "," + num(x);
  row += std::string(",") + (r.forward.satisfied && r.backward.satisfied ? "1" : "0");
  row += "," + (exact ? num(exact->boundary.stable_without_delay ? exact->boundary.round_trip : 0.0)
                      : std::string());
  return row;
}

}  // namespace

std::string header(const Spec& spec) {
  std::string h = "index,controller";
  for (const Axis& a : spec.axes) h += "," + a.name;
  return h + "," + kMetricColumns;
}

std::string evaluate_point(const Spec& spec, long index, const std::atomic<bool>* stop,
                           bool& interrupted) {
  const Point p = point_at(spec, index);
  std::optional<config::Scenario> s;
  std::optional<sim::Simulation> sim;
  try {
    s = point_scenario(spec, p);
    sim.emplace(config::make_simulation(*s, p.controller));
  } catch (const config::ConfigError& e) {
    interrupted = false;
    std::string row = point_prefix(p) + ",invalid," + no_commas(e.what());
    for (int i = 0; i < 13; ++i) row += ",";
    return row;
  }
  VerdictMonitor monitor(spec.verdict, s->ticks(), s->control_period);
  sim->set_monitor(&monitor);
  const sim::SimulationResult r = sim->run(false, nullptr, stop);
  interrupted = r.interrupted;
  return point_prefix(p) + "," + result_cells(*s, p.controller, r, monitor.verdict(r));
}

std::map<long, std::string> read_rows(const std::string& path, const std::string& header,
                                      long& dropped) {
  std::map<long, std::string> rows;
  dropped = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const size_t cells = static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  size_t pos = 0;
  bool first = true;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) {  // cut short by a kill: not a row
      ++dropped;
      break;
    }
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (first) {
      if (line != header)
        throw InputError(path + ": another table (its header is not this spec's)");
      first = false;
      continue;
    }
    char* end = nullptr;
    const long index = std::strtol(line.c_str(), &end, 10);
    if (static_cast<size_t>(std::count(line.begin(), line.end(), ',')) + 1 != cells ||
        end == line.c_str() || *end != ',') {
      ++dropped;
      continue;
    }
    rows[index] = line;
  }
  return rows;
}

void write_table(const std::string& path, const std::string& header,
                 const std::map<long, std::string>& rows) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << header << "\n";
    for (const auto& [index, row] : rows) out << row << "\n";
    out.close();
    if (!out) throw RunError(tmp + ": cannot write");
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace teleop::tools::sweep
