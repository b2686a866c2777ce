#include "teleop/io/summary.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::io {

using nlohmann::json;

json metrics_json(const sim::Metrics& m) {
  json j = {{"rms_tracking_error", m.rms_tracking_error},
          {"rms_delayed_tracking_error", m.rms_delayed_tracking_error},
          {"max_abs_energy_error", m.max_abs_energy_error},
          {"final_energy_error", m.final_energy_error},
          {"rms_energy_error", m.rms_energy_error},
          {"final_follower_energy", m.final_follower_energy},
          {"final_leader_energy", m.final_leader_energy},
          {"max_contact_force", m.max_contact_force}};
  if (!m.has_tracking_error()) {
    j["rms_tracking_error"] = nullptr;
    j["rms_delayed_tracking_error"] = nullptr;
    j["rms_unavailable"] = "the run ended before t_settle (tick " + std::to_string(m.settle_tick) +
                           "): the tracking error is taken over t >= t_settle only";
  }
  return j;
}

std::string rms_text(const sim::Metrics& m, double rms) {
  if (!m.has_tracking_error()) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5f", rms);
  return buf;
}

json stability_json(const control::ChannelStability& c) {
  json j = {
      {"bound", c.bound}, {"d_max", c.d_max}, {"ddot_max", c.ddot_max}, {"satisfied", c.satisfied}};
  if (!c.satisfied) j["reason"] = c.reason;
  return j;
}

json cut_json(const sim::CutMetrics& c) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"length", c.length},
          {"fraction_cut", c.fraction_cut},
          {"contact_losses", c.contact_losses},
          {"longest_gap", c.longest_gap},
          {"ticks_cutting", c.ticks_cutting},
          {"force_mean", num(c.force_mean)},
          {"force_std", num(c.force_std)},
          {"deviation_rms", num(c.deviation_rms)},
          {"deviation_max", num(c.deviation_max)}};
}

json saturation_json(const sim::SaturationCounts& c, bool leader) {
  json j = {{"torque_ticks", c.torque_ticks}};
  if (leader) j["force_ticks"] = c.force_ticks;
  return j;
}

json saturation_json(const sim::RunSaturation& s) {
  return {{"leader", saturation_json(s.leader, true)},
          {"follower", saturation_json(s.follower, false)}};
}

json summary_json(const config::Scenario& s, const std::vector<ControllerSummary>& runs) {
  json controllers = json::object(), stability = json::object();
  bool interrupted = false;
  double duration = s.duration;
  for (const ControllerSummary& r : runs) {
    const std::string& name = r.controller;
    json m = metrics_json(r.metrics);
    m["wall_time_s"] = r.wall_time_s;
    if (r.interrupted) {
      m["interrupted_at"] = static_cast<double>(r.ticks) * s.control_period;
      interrupted = true;
    }
    if (r.diverged) m["diverged_at"] = static_cast<double>(r.ticks) * s.control_period;
    if (r.cut) m["cut"] = cut_json(*r.cut);
    if (r.saturation) m["saturation"] = saturation_json(*r.saturation);
    controllers[name] = m;
    stability[name] = {{"forward", stability_json(r.forward)},
                       {"backward", stability_json(r.backward)}};
  }
  json j = {{"scenario", s.name},
            {"duration", duration},
            {"controllers", controllers},
            {"stability", stability}};
  if (interrupted) j["interrupted"] = true;
  return j;
}

json summary_json(const config::Scenario& s, const std::vector<sim::SimulationResult>& results) {
  std::vector<ControllerSummary> runs;
  runs.reserve(results.size());
  for (const sim::SimulationResult& r : results) {
    ControllerSummary c;
    c.controller = r.controller;
    c.metrics = r.metrics;
    c.forward = r.forward;
    c.backward = r.backward;
    c.wall_time_s = r.wall_time_s;
    c.ticks = r.ticks;
    c.interrupted = r.interrupted;
    c.diverged = r.diverged;
    c.cut = r.cut;
    c.saturation = r.saturation;
    runs.push_back(c);
  }
  return summary_json(s, runs);
}

void write_json(const std::string& path, const json& j) {
  std::ofstream out(path);
  if (!out) throw RunError(path + ": cannot open for writing");
  out << j.dump(1) << '\n';
  out.flush();  // the bytes reach the file (or fail) here, not in the destructor
  out.close();
  if (!out) throw RunError(path + ": write failed (disk full?)");
}

}  // namespace teleop::io
