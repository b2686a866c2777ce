#pragma once

#include <Eigen/Core>

namespace teleop::sim {

/// The metrics of docs/simulation.md §5 for one controller run.
/// A run that ends before t_settle (Ctrl-C, a killed peer, a short run) has no tracking
/// error: settled_ticks is 0 and the summaries write null with the reason, never 0.
struct Metrics {
  double rms_tracking_error = 0.0;          // rad, ‖q_l − q_f‖ over t ≥ t_settle
  double rms_delayed_tracking_error = 0.0;  // rad, ‖q_l^d − q_f‖ over t ≥ t_settle
  long settle_tick = 0;                     // round(t_settle / h)
  long settled_ticks = 0;                   // ticks at or after settle_tick in the run
  bool has_tracking_error() const noexcept { return settled_ticks > 0; }
  double max_abs_energy_error = 0.0;        // J, all ticks
  double final_energy_error = 0.0;          // J
  double rms_energy_error = 0.0;            // J
  double final_follower_energy = 0.0;       // J
  double final_leader_energy = 0.0;         // J
  double max_contact_force = 0.0;           // N, true F_e
};

/// E(t_k) = h Σ_{j<k} P(t_j): a left Riemann sum (paper eq. 21, docs/simulation.md §4).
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

}  // namespace teleop::sim
