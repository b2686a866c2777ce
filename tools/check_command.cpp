#include <algorithm>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "exact_boundary.hpp"
#include "teleop/config/registry.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/delay/piecewise_linear_delay.hpp"
#include "teleop/sim/metrics.hpp"

namespace teleop::tools {
namespace {

struct CheckOptions {
  std::string config;
  std::string controller;
  std::vector<std::string> sets;
  std::vector<std::string> plugins;
};

/// The exact boundary beside Theorem 1 when the scenario is the linear one-joint loop
/// (docs/sweep.md, "The exact boundary"); one line saying why not otherwise.
void print_exact_boundaries(const config::Scenario& s, const std::vector<std::string>& types) {
  std::string why_not;
  for (const std::string& t : types) {
    const auto c = exact_case(s, t, why_not);
    if (!c) {
      std::printf("%-11s exact    no exact boundary known for this scenario: %s\n", t.c_str(),
                  why_not.c_str());
      continue;
    }
    std::printf("%-11s exact    J %.6g kg m^2, kd %g, kb %g, B %g, eta %g: %s\n", t.c_str(),
                c->loop.J, c->loop.kd, c->loop.kb, c->loop.B, c->loop.eta,
                c->boundary.text.c_str());
    std::printf("%-11s exact    this scenario's round trip %.6f s: %s\n", t.c_str(), c->round_trip,
                c->stable() ? "stable" : "UNSTABLE");
  }
}

/// A passivity-based type (config::PassivityBasis): covered when each channel's delay is
/// constant, or varies with |ḋ| < 1 and the type's gain covers that.
bool check_passivity(const std::string& t, const config::PassivityBasis& basis,
                     const delay::DelayProfile& fwd, const delay::DelayProfile& bwd,
                     const config::Scenario& s) {
  std::printf("%-11s rests on %s\n", t.c_str(), basis.text.c_str());
  bool ok = true;
  for (int dir = 0; dir < 2; ++dir) {
    const delay::DelayProfile& d = dir == 0 ? fwd : bwd;
    const auto c = control::check_channel(d, 0.0, 0.0, s.ticks(), s.control_period);
    const double rate = std::max(c.ddot_max, c.ddot_sup);
    const bool constant = rate == 0.0;
    const bool holds =
        basis.covers_constant && (constant || (basis.covers_rate_below_one && rate < 1.0));
    std::printf("%-11s %-8s passivity  d_max %.4f s  max|d'| %.4f  %s\n", t.c_str(),
                dir == 0 ? "forward" : "backward", c.d_max, rate,
                holds ? (constant ? "holds (constant delay)" : "holds (|d'| < 1)")
                : !basis.covers_constant      ? "FAILS: passivity is not enforced"
                : basis.covers_rate_below_one ? "FAILS: |d'| reaches 1"
                                              : "FAILS: the delay is not constant");
    ok = ok && holds;
  }
  return ok;
}

/// The type's basis for the scenario's parameters (controller.<type>, {} when absent).
config::PassivityBasis configured_basis(const config::ControllerEntry& e,
                                        const config::Scenario& s) {
  if (!e.configured_passivity) return *e.passivity;
  static const nlohmann::json kNone = nlohmann::json::object();
  const nlohmann::json& c = s.json.at("controller");
  const std::string path = "controller." + e.name;
  return e.configured_passivity(c.contains(e.name) ? config::JsonObject(c.at(e.name), path)
                                                   : config::JsonObject(kNone, path));
}

int run_check(const CheckOptions& o) {
  load_plugins(o.plugins);
  const config::Scenario s = config::load_scenario(o.config, o.sets);
  const std::vector<std::string> types = controller_list(o.controller, s.controller_type);
  const auto fwd = config::make_delay(s.forward);
  const auto bwd = config::make_delay(s.backward);
  const double mu = s.stability_mu;
  std::printf("scenario %s: Theorem 1 (paper eq. 18), mu = %g, sampled at the %ld ticks\n",
              s.name.c_str(), mu, s.ticks() + 1);
  std::printf("  forward  (leader -> follower): %s\n", fwd->describe().c_str());
  std::printf("  backward (follower -> leader): %s\n", bwd->describe().c_str());
  // The channel's release rule needs |d'| < 1 (docs/system.md, "The channel"); it does not
  // depend on the controller. sup |d'| is exact for trace and ou (piecewise linear).
  for (int dir = 0; dir < 2; ++dir) {
    const delay::DelayProfile& d = dir == 0 ? *fwd : *bwd;
    const auto c = control::check_channel(d, 0.0, mu, s.ticks(), s.control_period);
    const char* how = dynamic_cast<const delay::PiecewiseLinearDelay*>(&d)
                          ? "exact, piecewise linear"
                          : "sampled at the ticks";
    if (c.rate_below_one)
      std::printf(
          "  %-8s |d'| < 1 holds (max |d'| %.4f, %s): the channel releases at "
          "r - d(r) = a\n",
          dir == 0 ? "forward" : "backward", c.ddot_sup, how);
    else
      std::printf(
          "  %-8s |d'| < 1 does not hold (max |d'| %.4f, %s): the channel falls "
          "back to FIFO release at a + d(a), in arrival order\n",
          dir == 0 ? "forward" : "backward", c.ddot_sup, how);
  }
  bool all_ok = true;
  for (const std::string& t : types) {
    if (const config::ControllerEntry* e = config::Registry::global().controller(t);
        e && e->passivity) {
      all_ok = check_passivity(t, configured_basis(*e, s), *fwd, *bwd, s) && all_ok;
      continue;
    }
    const double bound = config::theorem1_bound(t, s.controller, mu);
    for (int dir = 0; dir < 2; ++dir) {
      const auto c =
          control::check_channel(dir == 0 ? *fwd : *bwd, bound, mu, s.ticks(), s.control_period);
      std::printf("%-11s %-8s bound %.4f s  d_max %.4f s  max|d'| %.4f  %s%s\n", t.c_str(),
                  dir == 0 ? "forward" : "backward", c.bound, c.d_max, c.ddot_max,
                  c.satisfied ? "holds" : "FAILS: ", c.reason.c_str());
      all_ok = all_ok && c.satisfied;
    }
  }
  std::printf("%s\n", all_ok ? "all conditions hold"
                             : "some condition fails: stability is not guaranteed (Theorem 1 or "
                               "passivity, above)");
  print_exact_boundaries(s, types);
  return all_ok ? 0 : 1;
}

}  // namespace

Action add_check_command(CLI::App& app) {
  auto o = std::make_shared<CheckOptions>();
  app.add_option("config", o->config, "scenario JSON")->required();
  app.add_option("--controller", o->controller,
                 "controller type to check, or all (default: the config's)");
  app.add_option("--set", o->sets, "override a config field: path=value")->type_name("K=V");
  add_plugin_option(app, o->plugins);
  return [o] { return run_check(*o); };
}

}  // namespace teleop::tools
