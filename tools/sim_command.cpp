#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/sim/simulation.hpp"

namespace teleop::tools {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct SimOptions {
  std::string config;
  std::string controllers;
  double duration = 0.0;
  std::vector<std::string> sets;
  std::vector<std::string> plugins;
  std::string out;
  int jobs = 0;
  bool quiet = false;
};

void print_table(const std::vector<sim::SimulationResult>& results, const config::Scenario& s) {
  std::printf("%-11s %10s %10s %10s %10s %10s %10s %10s %9s %9s\n", "controller", "rms_track",
              "rms_dtrack", "max|eE|", "final_eE", "rms_eE", "E_follower", "E_leader", "max_Fe",
              "wall_ms");
  for (const auto& r : results) {
    const auto& m = r.metrics;
    std::printf("%-11s %10s %10s %10.6f %10.6f %10.6f %10.6f %10.6f %9.4f %9.2f\n",
                r.controller.c_str(), io::rms_text(m, m.rms_tracking_error).c_str(),
                io::rms_text(m, m.rms_delayed_tracking_error).c_str(), m.max_abs_energy_error,
                m.final_energy_error, m.rms_energy_error, m.final_follower_energy,
                m.final_leader_energy, m.max_contact_force, 1e3 * r.wall_time_s);
  }
  std::printf("units: rad (tracking), J (energies), N (force); wall_ms = tick loop only\n");
  std::vector<std::pair<std::string, sim::CutMetrics>> cuts;
  for (const auto& r : results)
    if (r.cut) cuts.emplace_back(r.controller, *r.cut);
  print_cut_table(cuts, s);
}

// What `teleop sim` runs, loaded before any run starts.
struct SimPlan {
  config::Scenario s;
  std::vector<std::string> types;
  // Built here, not in the workers: a registered type's parameters may still be refused.
  std::vector<sim::Simulation> sims;
  std::string out;
};

// The plugins, the scenario with --set and --duration, one simulation per controller, the
// output directory. Returns kExitUsage (with the reason on stderr) or 0.
int load_sim(const SimOptions& o, SimPlan& p) {
  std::vector<std::string> sets = o.sets;
  if (o.duration > 0) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "duration=%.17g", o.duration);
    sets.emplace_back(buf);
  }
  if (!load_plugins("teleop sim", o.plugins)) return kExitUsage;
  try {
    p.s = config::load_scenario(o.config, sets);
    p.types = controller_list(o.controllers, p.s.controller_type);
    for (const std::string& t : p.types) p.sims.push_back(config::make_simulation(p.s, t));
  } catch (const config::ConfigError& e) {
    std::cerr << "teleop sim: " << e.what() << "\n";
    return kExitUsage;
  }
  p.out = o.out.empty() ? "out/" + p.s.name : o.out;
  try {
    std::filesystem::create_directories(p.out);
  } catch (const std::exception& e) {
    std::cerr << "teleop sim: --out " << p.out << ": " << e.what() << "\n";
    return kExitUsage;
  }
  return 0;
}

// Every simulation of the plan on --jobs threads (one per core by default), with the
// progress lines; stops early on SIGINT/SIGTERM.
std::vector<sim::SimulationResult> run_all(const SimOptions& o, SimPlan& p) {
  const config::Scenario& s = p.s;
  const std::vector<std::string>& types = p.types;
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const size_t jobs = std::min<size_t>(types.size(), o.jobs > 0 ? static_cast<size_t>(o.jobs) : hw);
  std::vector<sim::SimulationResult> results(types.size());
  std::mutex print_mutex;
  std::atomic<size_t> next{0};
  auto worker = [&] {
    for (size_t i; (i = next.fetch_add(1)) < types.size();) {
      const char* name = types[i].c_str();
      sim::Simulation& sim = p.sims[i];
      auto progress = [&](long k, long K) {
        if (o.quiet || k == 0) return;
        std::lock_guard<std::mutex> lock(print_mutex);
        std::fprintf(stderr, "  %-11s %5.1f / %.1f s simulated\n", name, k * s.control_period,
                     K * s.control_period);
      };
      std::function<void(long, long)> cb;
      if (types.size() == 1) cb = progress;
      results[i] = sim.run(true, cb, &g_stop);
      if (!o.quiet) {
        std::lock_guard<std::mutex> lock(print_mutex);
        std::fprintf(stderr, "  %-11s done in %.1f ms%s\n", name, 1e3 * results[i].wall_time_s,
                     results[i].interrupted ? " (interrupted)" : "");
      }
    }
  };
  if (!o.quiet) {
    std::fprintf(stderr, "teleop sim: %s, %.1f s, %zu controller(s) on %zu thread(s)\n",
                 s.name.c_str(), s.duration, types.size(), jobs);
    if (s.device.leader_external || s.device.follower_external)
      std::fprintf(stderr,
                   "  device boundary modelled (docs/simulation.md §8): %s%s%s, commands "
                   "applied %d tick(s) late\n",
                   s.device.leader_external ? "leader" : "",
                   s.device.leader_external && s.device.follower_external ? " and " : "",
                   s.device.follower_external ? "follower" : "", s.device.command_delay_ticks);
  }
  std::vector<std::thread> pool;
  for (size_t j = 1; j < jobs; ++j) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return results;
}

// The exit code of the finished runs: interrupted, or 1 when one diverged (with the reason).
int end_code(const std::vector<sim::SimulationResult>& results, const config::Scenario& s) {
  if (g_stop.load()) {
    std::fprintf(stderr, "teleop sim: interrupted; partial results written\n");
    return kExitInterrupted;
  }
  int code = 0;
  for (const auto& r : results)
    if (r.diverged) {
      std::fprintf(stderr,
                   "teleop sim: %s diverged at t = %.3f s (a joint velocity above %.0f rad/s): "
                   "the RK4 with physics_substeps = %d is unstable for these gains and "
                   "inertias; raise physics_substeps or lower controller.kd / controller.B\n",
                   r.controller.c_str(), r.ticks * s.control_period,
                   sim::Simulation::kDivergedVelocity, s.physics_substeps);
      code = 1;
    }
  return code;
}

int run_sim(const SimOptions& o) {
  SimPlan p;
  if (const int rc = load_sim(o, p); rc != 0) return rc;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::vector<sim::SimulationResult> results = run_all(o, p);
  try {
    for (const auto& r : results) r.log->write_csv(p.out + "/" + r.controller + ".csv");
    for (const auto& r : results)
      if (r.cut) r.cut_path.write_csv(p.out + "/cut_" + r.controller + ".csv");
    io::write_json(p.out + "/summary.json", io::summary_json(p.s, results));
    io::write_json(p.out + "/scenario.json", p.s.json);
  } catch (const std::exception& e) {
    std::cerr << "teleop sim: " << e.what() << "\n";
    return 1;
  }
  print_table(results, p.s);
  std::printf("wrote %s/summary.json and %zu CSV file(s)\n", p.out.c_str(), results.size());
  return end_code(results, p.s);
}

}  // namespace

Action add_sim_command(CLI::App& app) {
  auto o = std::make_shared<SimOptions>();
  app.add_option("config", o->config, "scenario JSON, e.g. config/paper.json")->required();
  app.add_option("--controller", o->controllers,
                 "all, or a comma-separated list of p_d,pd_d,pd_d_gamma,pd_d_e,afpd_d and "
                 "the plugins' types (default: the config's controller.type)");
  app.add_option("--duration", o->duration, "simulated time in s (overrides the config)")
      ->check(CLI::PositiveNumber);
  app.add_option("--set", o->sets,
                 "override a config field: path=value, JSON value syntax, e.g. "
                 "--set controller.kd=4 --set delay.forward=@profile.json")
      ->type_name("K=V");
  app.add_option("--out", o->out, "output directory (default: out/<scenario name>)");
  app.add_option("--jobs", o->jobs, "parallel runs (default: one per core)")
      ->check(CLI::PositiveNumber);
  add_plugin_option(app, o->plugins);
  app.add_flag("--quiet", o->quiet, "no progress output");
  return [o] { return run_sim(*o); };
}

}  // namespace teleop::tools
