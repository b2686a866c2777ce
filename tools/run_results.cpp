// `teleop run`'s results step (run_results.hpp) and the result table that `teleop merge`
// prints too (commands.hpp).
#include "run_results.hpp"

#include <cstdio>
#include <exception>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/io/run_logs.hpp"

namespace teleop::tools {

namespace fs = std::filesystem;

namespace {

constexpr const char* kCmd = "teleop run";

// The teleop-device summaries in a pair's folder (<side>-device.json, docs/devices.md) into
// its summary.json's runtime.devices, and one line each on stdout. Throws std::runtime_error
// for one that is there but not JSON.
void add_device_summaries(const fs::path& dir, nlohmann::json& summary) {
  for (const char* side : {"leader", "follower"}) {
    const fs::path f = dir / (std::string(side) + "-device.json");
    std::ifstream in(f);
    if (!in) continue;
    const nlohmann::json d = nlohmann::json::parse(in, nullptr, false);
    if (d.is_discarded()) throw std::runtime_error(f.string() + ": not JSON");
    summary["runtime"]["devices"][side] = d;
    const nlohmann::json& c = d.value("commands", nlohmann::json::object());
    const nlohmann::json& h = d.value("hold", nlohmann::json::object());
    std::printf(
        "device %-8s commands accepted %llu, rejected %llu; holds %llu (%.3f s); "
        "command latency p50 %.0f us, p99 %.0f us\n",
        side, c.value("accepted", 0ull),
        c.value("rejected", nlohmann::json::object()).value("total", 0ull),
        h.value("entries", 0ull), h.value("held_s", 0.0),
        c.value("latency_us", nlohmann::json::object()).value("p50", 0.0),
        c.value("latency_us", nlohmann::json::object()).value("p99", 0.0));
  }
  if (summary.contains("runtime") && summary["runtime"].contains("devices"))
    io::write_json((dir / "summary.json").string(), summary);
}

// One pair's logs merged and its table printed; false (with the reason on stderr) if not.
bool write_pair_outputs(const RunPlan& plan, int p, bool quiet, double wall,
                        nlohmann::json& pairs_summary) {
  const config::Scenario& s = plan.scenario;
  const int pairs = static_cast<int>(plan.layout.pair_dirs.size());
  const fs::path& dir = plan.layout.pair_dirs[static_cast<std::size_t>(p)];
  const std::string tag = pairs > 1 ? "pair " + std::to_string(p) + ": " : "";
  try {
    std::vector<std::string> warnings;
    const io::RunResults res =
        io::write_run_results(s, dir.string(), (plan.layout.out / "channel.json").string(),
                                   pairs > 1 ? p : -1, wall, warnings);
    for (const std::string& w : warnings)
      std::fprintf(stderr, "%s: warning: %s%s\n", kCmd, tag.c_str(), w.c_str());
    const io::ControllerSummary& cs = res.summary;
    nlohmann::json summary = res.summary_json;
    if (pairs > 1) std::printf("pair %d (%s)\n", p, dir.string().c_str());
    print_run_result(s, s.controller_type, res.merged, res.runtime, wall);
    add_device_summaries(dir, summary);
    pairs_summary[std::to_string(p)] = summary;
    if (cs.interrupted && !quiet)
      std::fprintf(stderr, "%s: %sthe logs end at t = %.3f s of %.3f s\n", kCmd, tag.c_str(),
                   static_cast<double>(cs.ticks) * s.control_period, s.duration);
    return true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %sno summary: %s\n", kCmd, tag.c_str(), e.what());
    return false;
  }
}

}  // namespace

bool write_run_outputs(const RunPlan& plan, bool quiet, double wall) {
  const config::Scenario& s = plan.scenario;
  const fs::path& out = plan.layout.out;
  const int pairs = static_cast<int>(plan.layout.pair_dirs.size());
  nlohmann::json pairs_summary = nlohmann::json::object();
  bool merged_all = true;
  for (int p = 0; p < pairs; ++p)
    merged_all = write_pair_outputs(plan, p, quiet, wall, pairs_summary) && merged_all;
  if (pairs > 1 && !pairs_summary.empty()) {
    // One document for the whole run; each pair-P/ holds the `teleop sim` layout.
    const nlohmann::json top = {
        {"scenario", s.name}, {"duration", s.duration}, {"pairs", pairs_summary}};
    try {
      io::write_json((out / "summary.json").string(), top);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", kCmd, e.what());
      merged_all = false;
    }
  }
  if (merged_all)
    std::printf("wrote %s/summary.json, %s.csv and scenario.json%s\n", out.string().c_str(),
                s.controller_type.c_str(), pairs > 1 ? " (per pair under pair-<P>/)" : "");
  return merged_all;
}

void print_run_result(const config::Scenario& scenario, const std::string& controller,
                      const io::MergedLogs& m, const nlohmann::json& rt, double wall) {
  const sim::Metrics& x = m.metrics;
  std::printf("%-11s %10s %10s %10s %10s %10s %9s %9s\n", "controller", "rms_track", "rms_dtrack",
              "max|eE|", "final_eE", "rms_eE", "max_Fe", "wall_s");
  std::printf("%-11s %10s %10s %10.6f %10.6f %10.6f %9.4f %9.2f\n", controller.c_str(),
              io::rms_text(x, x.rms_tracking_error).c_str(),
              io::rms_text(x, x.rms_delayed_tracking_error).c_str(), x.max_abs_energy_error,
              x.final_energy_error, x.rms_energy_error, x.max_contact_force, wall);
  auto num = [](const nlohmann::json& j, const char* a, const char* b = nullptr) -> std::string {
    const nlohmann::json* v = &j;
    for (const char* k : {a, b}) {
      if (k == nullptr) break;
      if (!v->is_object() || !v->contains(k)) return "-";
      v = &(*v)[k];
    }
    if (v->is_object() && v->contains("total")) v = &(*v)["total"];
    if (!v->is_number()) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v->get<double>());
    return buf;
  };
  for (const char* side : {"leader", "follower"}) {
    const nlohmann::json& s = rt.value(side, nlohmann::json::object());
    const std::string fault = s.is_object() && s.contains("fault") && s["fault"].is_string()
                                  ? s["fault"].get<std::string>()
                                  : "none";
    std::printf(
        "%-8s jitter p99 %s us, p99.9 %s us, max %s us; overruns %s, rejected %s, lost %s, "
        "safe-holds %s, received %s; modes: %ld engaged, %ld safe-hold ticks%s%s\n",
        side, num(s, "period_jitter_us", "p99").c_str(), num(s, "period_jitter_us", "p999").c_str(),
        num(s, "period_jitter_us", "max").c_str(), num(s, "overruns").c_str(),
        num(s, "rejected").c_str(), num(s, "lost").c_str(), num(s, "safe_hold_entries").c_str(),
        num(s, "samples_received").c_str(),
        side[0] == 'l' ? m.leader_modes[1] : m.follower_modes[1],
        side[0] == 'l' ? m.leader_modes[2] : m.follower_modes[2], fault == "none" ? "" : "; FAULT ",
        fault == "none" ? "" : fault.c_str());
  }
  const nlohmann::json& ch = rt.value("channel", nlohmann::json::object());
  for (const char* d : {"forward", "backward"}) {
    const nlohmann::json& s = ch.value(d, nlohmann::json::object());
    std::printf(
        "channel %-8s %s received, %s forwarded, %s dropped, %s duplicated; release "
        "error p99 %s us, max %s us\n",
        d, num(s, "received").c_str(), num(s, "forwarded").c_str(), num(s, "dropped").c_str(),
        num(s, "duplicated").c_str(), num(s, "release_error_us", "p99").c_str(),
        num(s, "release_error_us", "max").c_str());
  }
  std::printf("units: rad (tracking), J (energies), N (force); wall_s = real run time\n");
  if (m.cut) print_cut_table({{controller, *m.cut}}, scenario);
}

}  // namespace teleop::tools
