#pragma once

#include <optional>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/control/delay_boundary.hpp"

// Whether a scenario is the linear one-joint loop of docs/sweep.md ("The exact boundary")
// for a controller type, and its exact boundary then. Shared by `teleop check` and
// `teleop sweep`.
namespace teleop::tools {

struct ExactCase {
  control::LinearLoop loop;
  control::DelayBoundary boundary;
  double round_trip = 0.0;  // s, the scenario's d_fwd + d_bwd (constant delays)
  bool stable() const { return boundary.stable_without_delay && round_trip < boundary.round_trip; }
};

/// nullopt with `why_not` set when the scenario or the type is not that loop: one planar
/// link, equal inertias, gravity 0, environment "none", operator K = B = 0, constant delays,
/// a type without the fuzzy term (and without force terms, or an ideal zero-offset sensor).
std::optional<ExactCase> exact_case(const config::Scenario& s, const std::string& type,
                                    std::string& why_not);

}  // namespace teleop::tools
