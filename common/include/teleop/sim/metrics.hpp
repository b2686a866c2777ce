#pragma once

#include <Eigen/Core>
#include <string>

#include "teleop/control/controller.hpp"
#include "teleop/delay/delay_profile.hpp"

namespace teleop::sim {

/// The metrics of control.md §7 for one controller run.
struct Metrics {
  double rms_tracking_error = 0.0;          // rad, ‖q_l − q_f‖ over t ≥ t_settle
  double rms_delayed_tracking_error = 0.0;  // rad, ‖q_l^d − q_f‖ over t ≥ t_settle
  double max_abs_energy_error = 0.0;        // J, all ticks
  double final_energy_error = 0.0;          // J
  double rms_energy_error = 0.0;            // J
  double final_follower_energy = 0.0;       // J
  double final_leader_energy = 0.0;         // J
  double max_contact_force = 0.0;           // N, true F_e
};

/// E(t_k) = h Σ_{j<k} P(t_j): a left Riemann sum (paper eq. 21, control.md §7).
class EnergyIntegrator {
 public:
  double value() const noexcept { return e_; }
  void add(double power, double h) noexcept { e_ += h * power; }

 private:
  double e_ = 0.0;
};

/// Streams the per-tick quantities into the metrics; the batch simulator and the
/// distributed run (from its logs) share it, so both compute the same numbers.
class MetricsAccumulator {
 public:
  /// settle_tick = round(t_settle / h), t_settle = min(5 s, duration / 2).
  explicit MetricsAccumulator(long settle_tick) : settle_(settle_tick) {}
  static long settle_tick(double duration, double period);

  void add(long k, double tracking_error, double delayed_tracking_error, double e_follower,
           double e_leader, double contact_force) noexcept;
  Metrics result() const;

 private:
  long settle_;
  long n_settled_ = 0, n_ = 0;
  double sum_track2_ = 0, sum_dtrack2_ = 0, sum_e2_ = 0, max_abs_e_ = 0, last_e_ = 0;
  double last_ef_ = 0, last_el_ = 0, max_f_ = 0;
};

/// Theorem 1 (paper eq. 18) per channel, control.md §7.
struct ChannelStability {
  double bound = 0.0;     // s: the delay bound of eq. 18 (eq. 19 for pd_d_gamma)
  double d_max = 0.0;     // s: max d over the ticks
  double ddot_max = 0.0;  // max |ḋ| over the ticks
  /// sup |ḋ| over [0, K h] in continuous time: exact for piecewise-linear profiles
  /// (trace, ou), whose steep segments may lie between ticks; ddot_max for the others.
  double ddot_sup = 0.0;
  /// ddot_sup < 1: the channel's release rule r − d(r) = a has one solution per arrival
  /// and keeps arrival order. Otherwise the channel falls back to FIFO release at a + d(a)
  /// (system.md, "The channel"; delay/release_time.hpp).
  bool rate_below_one = true;
  bool satisfied = false;  // d_max < bound and max(ddot_max, ddot_sup) ≤ μ < 1
  std::string reason;      // why not, empty when satisfied
};

/// The bound for a controller type. For η "estimated" the worst case of η² = 1 − ḋ̂ with
/// ḋ̂ ≥ −μ, i.e. η² = 1 + μ, is used (the clamp of control.md §4).
double theorem1_bound(control::ControllerType type, const control::ControllerParams& p, double mu);

ChannelStability check_channel(const delay::DelayProfile& d, double bound, double mu, long ticks,
                               double period);

}  // namespace teleop::sim
