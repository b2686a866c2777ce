#pragma once

// Theorem 1 of the paper (eqs. 18-19): the delay bound of each controller and the check of
// a channel's delay profile against it. Used by `teleop check`, the batch simulator's
// summary and the distributed run's summary.

#include <string>

#include "teleop/control/controller.hpp"
#include "teleop/delay/delay_profile.hpp"

namespace teleop::control {

/// Theorem 1 (paper eq. 18) per channel, docs/controllers.md §6.
struct ChannelStability {
  double bound = 0.0;     // s: the delay bound of eq. 18 (eq. 19 for pd_d_gamma)
  double d_max = 0.0;     // s: max d over the ticks
  double ddot_max = 0.0;  // max |ḋ| over the ticks
  /// sup |ḋ| over [0, K h] in continuous time: exact for piecewise-linear profiles
  /// (trace, ou), whose steep segments may lie between ticks; ddot_max for the others.
  double ddot_sup = 0.0;
  /// ddot_sup < 1: the channel's release rule r − d(r) = a has one solution per arrival
  /// and keeps arrival order. Otherwise the channel falls back to FIFO release at a + d(a)
  /// (docs/system.md, "The channel"; delay/release_time.hpp).
  bool rate_below_one = true;
  bool satisfied = false;  // d_max < bound and max(ddot_max, ddot_sup) ≤ μ < 1
  std::string reason;      // why not, empty when satisfied
};

/// The bound for a controller type. For η "estimated" the worst case of η² = 1 − ḋ̂ with
/// ḋ̂ ≥ −μ, i.e. η² = 1 + μ, is used (the clamp of docs/controllers.md §3).
double theorem1_bound(ControllerType type, const ControllerParams& p, double mu);

/// bound NaN: a controller type Theorem 1 does not cover (never satisfied, says so).
ChannelStability check_channel(const delay::DelayProfile& d, double bound, double mu, long ticks,
                               double period);

}  // namespace teleop::control
