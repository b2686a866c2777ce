#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "teleop/delay/piecewise_linear_delay.hpp"

namespace teleop::delay {

struct OuParams {
  double mean = 0.0;   // s: the level the delay reverts to
  double sigma = 0.0;  // s: stationary standard deviation of the (unclamped) process
  double tau = 1.0;    // s: correlation time (autocorrelation e^{−|Δt|/τ})
  double min = 0.0;    // s: lower clamp, ≥ 0
  double max = 0.0;    // s: upper clamp; also upper_bound()
  double dt = 1e-3;    // s: grid step of the path
  std::uint64_t seed = 1;
};

/// Ornstein–Uhlenbeck jitter around a mean (docs/system.md, "The channel": "ou"):
/// x is a stationary OU process with mean `mean`, standard deviation `sigma` and
/// correlation time `tau`, sampled exactly on the grid t_k = k·dt; d(t) is the linear
/// interpolation of clamp(x_k, min, max) between grid points, and rate(t) is the slope of
/// the grid segment holding t (the right derivative). The grid step is also the path's
/// smoothing scale: an OU path is nowhere differentiable, so max |ḋ| grows like
/// sigma·sqrt(2/(tau·dt)) as dt shrinks; `teleop check` reports it.
///
/// d(t) is a pure function of (parameters, seed, t): the path is built by dyadic
/// Ornstein–Uhlenbeck bridges over 2^L grid steps (L ≈ log2(1e7 s / dt)), each midpoint
/// drawn from a counter-based generator keyed by the seed and the midpoint's index, so
/// any t is evaluated in O(L) without storing the path and the value does not depend on
/// the order of evaluation. Nothing is allocated after construction; evaluation is
/// thread-safe. Before t = 0 the delay is d(0); after the horizon (≈ 10^7 s) it is held.
class OuDelay final : public PiecewiseLinearDelay {
 public:
  /// Throws InputError (exit 2) unless sigma ≥ 0, tau > 0, dt > 0, 0 ≤ min ≤ mean ≤ max.
  explicit OuDelay(const OuParams& p);

  double delay(double t) const noexcept override;
  double rate(double t) const noexcept override;
  double upper_bound() const noexcept override { return p_.max; }
  std::string describe() const override;
  std::unique_ptr<DelayProfile> clone() const override;
  double max_delay(double t0, double t1) const override;
  double max_abs_rate(double t0, double t1) const override;

  const OuParams& params() const noexcept { return p_; }
  /// clamp(x_k, min, max), the delay at t = k·dt (s); k is clamped to [0, 2^L].
  double grid_value(std::int64_t k) const noexcept;
  /// 2^L·dt (s): the end of the generated path.
  double horizon() const noexcept { return static_cast<double>(n_) * p_.dt; }

 private:
  /// Clamped values at grid points k and k + 1, 0 ≤ k < 2^L.
  void segment(std::int64_t k, double& a, double& b) const noexcept;
  /// The grid segment holding t (−1 before 0, 2^L after the horizon) and the fraction.
  std::int64_t locate(double t, double& frac) const noexcept;
  /// A standard normal draw keyed by (seed, index).
  double gaussian(std::uint64_t index) const noexcept;
  double clamp(double x) const noexcept;

  OuParams p_;
  int levels_ = 0;
  std::int64_t n_ = 0;  // 2^levels_ grid steps
  std::uint64_t key_ = 0;
  std::vector<double> bridge_weight_, bridge_std_;  // per level ℓ (half-interval 2^ℓ steps)
  double x0_ = 0.0, xn_ = 0.0;                      // unclamped values at k = 0 and k = 2^L
  std::uint64_t id_ = 0;                            // tags the thread-local segment cache
};

}  // namespace teleop::delay
