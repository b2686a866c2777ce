#include "teleop/sim/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::sim {

long MetricsAccumulator::settle_tick(double duration, double period) {
  return std::lround(std::min(5.0, duration / 2.0) / period);
}

void MetricsAccumulator::add(long k, double tracking_error, double delayed_tracking_error,
                             double e_follower, double e_leader, double contact_force) noexcept {
  if (k >= settle_) {
    ++n_settled_;
    sum_track2_ += tracking_error * tracking_error;
    sum_dtrack2_ += delayed_tracking_error * delayed_tracking_error;
  }
  const double e = e_follower - e_leader;
  ++n_;
  sum_e2_ += e * e;
  max_abs_e_ = std::max(max_abs_e_, std::fabs(e));
  last_e_ = e;
  last_ef_ = e_follower;
  last_el_ = e_leader;
  max_f_ = std::max(max_f_, contact_force);
}

Metrics MetricsAccumulator::result() const {
  Metrics m;
  m.settle_tick = settle_;
  m.settled_ticks = n_settled_;
  if (n_settled_ > 0) {
    m.rms_tracking_error = std::sqrt(sum_track2_ / n_settled_);
    m.rms_delayed_tracking_error = std::sqrt(sum_dtrack2_ / n_settled_);
  }
  if (n_ > 0) m.rms_energy_error = std::sqrt(sum_e2_ / n_);
  m.max_abs_energy_error = max_abs_e_;
  m.final_energy_error = last_e_;
  m.final_follower_energy = last_ef_;
  m.final_leader_energy = last_el_;
  m.max_contact_force = max_f_;
  return m;
}

}  // namespace teleop::sim
