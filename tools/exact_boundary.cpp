#include "exact_boundary.hpp"

#include <cmath>

#include "teleop/config/registry.hpp"

namespace teleop::tools {
namespace {

/// The scenario's part of the conditions; "" when they hold. J is the link's inertia.
std::string scenario_conditions(const config::Scenario& s, double& J) {
  const auto& l = s.leader.robot;
  const auto& f = s.follower.robot;
  if (l.model != "planar" && l.model != "planar2") return "the robot model is not planar";
  if (s.dof() != 1) return "more than one joint";
  J = l.params.I[0] + l.params.m[0] * l.params.l[0] * l.params.l[0];
  const double Jf = f.params.I[0] + f.params.m[0] * f.params.l[0] * f.params.l[0];
  if (std::abs(J - Jf) > 1e-12 * std::max(J, Jf)) return "leader and follower inertias differ";
  if (s.gravity != 0.0) return "gravity is not 0";
  if (s.environment.type != "none") return "environment.type is not \"none\"";
  if (s.op.K != 0.0 || s.op.B != 0.0) return "the operator's K or B is not 0";
  if (s.forward.type != "constant" || s.backward.type != "constant")
    return "a delay profile is not constant";
  return "";
}

/// The type's part; "" when it holds. Sets η.
std::string type_conditions(const config::Scenario& s, const std::string& type, double& eta) {
  const auto t = control::parse_controller_type(type);
  if (t && *t == control::ControllerType::kAfpdD)
    return type + " is not a linear law (the fuzzy term)";
  if (!t) {
    const config::ControllerEntry* e = config::Registry::global().controller(type);
    return type + (e && e->passivity
                       ? " is not the P/PD+d loop: it rests on passivity (above)"
                       : " is not a linear law of the P/PD+d family (a plugin's type)");
  }
  const control::ControllerParams& p = s.controller;
  const bool force_auto = *t == control::ControllerType::kPdDE;
  const bool force_on = p.force_terms == control::ForceTerms::kOn ||
                        (p.force_terms == control::ForceTerms::kAuto && force_auto);
  if (force_on && (s.force_sensor.offset != 0.0 || s.force_sensor.noise_std != 0.0))
    return "the force terms see the sensor's offset or noise";
  // pd_d_gamma: γ = 1 under a constant delay; pd_d_e estimated: ḋ̂ = 0, η = 1.
  eta = 1.0;
  if (*t == control::ControllerType::kPdDE && p.eta_mode == control::EtaMode::kConstant)
    eta = p.eta_value;
  return "";
}

}  // namespace

std::optional<ExactCase> exact_case(const config::Scenario& s, const std::string& type,
                                    std::string& why_not) {
  double J = 0.0, eta = 1.0;
  why_not = scenario_conditions(s, J);
  if (why_not.empty()) why_not = type_conditions(s, type, eta);
  if (!why_not.empty()) return std::nullopt;
  ExactCase c;
  const bool pd = control::parse_controller_type(type) == control::ControllerType::kPD;
  c.loop = {J, pd ? 0.0 : s.controller.kd, s.controller.kb, s.controller.B, eta};
  c.boundary = control::linear_delay_boundary(c.loop);
  c.round_trip = s.forward.value + s.backward.value;
  return c;
}

}  // namespace teleop::tools
