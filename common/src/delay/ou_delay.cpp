#include "teleop/delay/ou_delay.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::delay {

namespace {

/// The path covers at least this long (s): about 116 days.
constexpr double kHorizon = 1e7;
constexpr int kMaxLevels = 62;
/// Keeps the OU draws apart from any other use of the same seed (loss, duplication).
constexpr std::uint64_t kSalt = 0x6f752d6a69747472ULL;  // "ou-jittr"
/// As docs/simulation.md §3: a t that is a multiple of dt up to round-off is that grid point.
constexpr double kGridEps = 1e-9;

/// SplitMix64 (Steele, Lea, Flood 2014): splitmix64(key + i) for i = 0, 1, 2… is the
/// SplitMix64 stream; used here as a counter-based generator.
std::uint64_t splitmix64(std::uint64_t x) noexcept {
  std::uint64_t z = x + 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::atomic<std::uint64_t> next_id{1};

/// The last segment looked up on this thread: delay(t) and rate(t) at the same t, and the
/// channel's Newton iterations, hit it.
struct SegmentCache {
  std::uint64_t id = 0;
  std::int64_t k = -1;
  double a = 0.0, b = 0.0;
};
thread_local SegmentCache cache;

}  // namespace

OuDelay::OuDelay(const OuParams& p) : p_(p), id_(next_id.fetch_add(1)) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(p.mean) || !finite(p.sigma) || !finite(p.tau) || !finite(p.min) || !finite(p.max) ||
      !finite(p.dt))
    throw InputError("ou: parameters must be finite");
  if (!(p.sigma >= 0.0)) throw InputError("ou: sigma must be >= 0");
  if (!(p.tau > 0.0)) throw InputError("ou: tau must be > 0");
  if (!(p.dt > 0.0)) throw InputError("ou: dt must be > 0");
  if (!(p.min >= 0.0 && p.min <= p.mean && p.mean <= p.max))
    throw InputError("ou: 0 <= min <= mean <= max expected");
  levels_ = static_cast<int>(std::ceil(std::log2(kHorizon / p.dt)));
  levels_ = std::clamp(levels_, 1, kMaxLevels);
  n_ = std::int64_t{1} << levels_;
  key_ = splitmix64(p.seed ^ kSalt);
  bridge_weight_.resize(static_cast<size_t>(levels_));
  bridge_std_.resize(static_cast<size_t>(levels_));
  for (int l = 0; l < levels_; ++l) {
    // Midpoint m of [a, b] with b − m = m − a = h: x_m | x_a, x_b is normal with mean
    // ρ (x_a + x_b)/(1 + ρ²) and variance σ² (1 − ρ²)/(1 + ρ²), ρ = e^{−h/τ} (about the
    // mean; the OU transition x_m | x_a ~ N(ρ x_a, σ²(1 − ρ²)) and Bayes).
    const double h = std::ldexp(p.dt, l);
    const double rho = std::exp(-h / p.tau);
    const double one_minus_rho2 = -std::expm1(-2.0 * h / p.tau);
    bridge_weight_[static_cast<size_t>(l)] = rho / (1.0 + rho * rho);
    bridge_std_[static_cast<size_t>(l)] = p.sigma * std::sqrt(one_minus_rho2 / (1.0 + rho * rho));
  }
  // The two ends: x_0 from the stationary law, x_N from the transition over N·dt.
  const double span = static_cast<double>(n_) * p.dt;
  const double rho_n = std::exp(-span / p.tau);
  x0_ = p.mean + p.sigma * gaussian(0);
  xn_ = p.mean + rho_n * (x0_ - p.mean) +
        p.sigma * std::sqrt(-std::expm1(-2.0 * span / p.tau)) *
            gaussian(static_cast<std::uint64_t>(n_));
}

std::unique_ptr<DelayProfile> OuDelay::clone() const { return std::make_unique<OuDelay>(p_); }

double OuDelay::gaussian(std::uint64_t index) const noexcept {
  // Box–Muller on two 53-bit uniforms, u1 in (0, 1] so that log(u1) is finite.
  const std::uint64_t h1 = splitmix64(key_ + 2 * index);
  const std::uint64_t h2 = splitmix64(key_ + 2 * index + 1);
  const double u1 = static_cast<double>((h1 >> 11) + 1) * 0x1p-53;
  const double u2 = static_cast<double>(h2 >> 11) * 0x1p-53;
  constexpr double kTwoPi = 6.283185307179586476925;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

double OuDelay::clamp(double x) const noexcept { return std::min(p_.max, std::max(p_.min, x)); }

void OuDelay::segment(std::int64_t k, double& a, double& b) const noexcept {
  if (cache.id == id_ && cache.k == k) {
    a = cache.a;
    b = cache.b;
    return;
  }
  std::int64_t lo = 0;  // the interval [lo, lo + 2^(l+1)] narrows to [k, k + 1]
  double x_lo = x0_, x_hi = xn_;
  for (int l = levels_ - 1; l >= 0; --l) {
    const std::int64_t mid = lo + (std::int64_t{1} << l);
    const size_t li = static_cast<size_t>(l);
    const double x_mid = p_.mean + bridge_weight_[li] * ((x_lo - p_.mean) + (x_hi - p_.mean)) +
                         bridge_std_[li] * gaussian(static_cast<std::uint64_t>(mid));
    if (k < mid) {
      x_hi = x_mid;
    } else {
      lo = mid;
      x_lo = x_mid;
    }
  }
  a = clamp(x_lo);  // lo == k
  b = clamp(x_hi);
  cache = SegmentCache{id_, k, a, b};
}

std::int64_t OuDelay::locate(double t, double& frac) const noexcept {
  frac = 0.0;
  if (!(t > 0.0)) return t == 0.0 ? 0 : -1;  // NaN: before the path
  const double s = t / p_.dt;
  if (!(s + kGridEps < static_cast<double>(n_))) return n_;
  const std::int64_t k = static_cast<std::int64_t>(std::floor(s + kGridEps));
  frac = std::max(0.0, s - static_cast<double>(k));
  return k;
}

double OuDelay::grid_value(std::int64_t k) const noexcept {
  if (k <= 0) return clamp(x0_);
  if (k >= n_) return clamp(xn_);
  double a, b;
  segment(k, a, b);
  return a;
}

double OuDelay::delay(double t) const noexcept {
  double frac;
  const std::int64_t k = locate(t, frac);
  if (k < 0) return clamp(x0_);
  if (k >= n_) return clamp(xn_);
  double a, b;
  segment(k, a, b);
  return a + frac * (b - a);
}

double OuDelay::rate(double t) const noexcept {
  double frac;
  const std::int64_t k = locate(t, frac);
  if (k < 0 || k >= n_) return 0.0;
  double a, b;
  segment(k, a, b);
  return (b - a) / p_.dt;
}

double OuDelay::max_delay(double t0, double t1) const {
  if (t1 < t0) std::swap(t0, t1);
  double m = std::max(delay(t0), delay(t1));
  double f;
  const std::int64_t k0 = std::max<std::int64_t>(0, locate(t0, f));
  const std::int64_t k1 = std::min(n_, locate(t1, f));
  for (std::int64_t k = k0 + 1; k <= k1; ++k) m = std::max(m, grid_value(k));
  return m;
}

double OuDelay::max_abs_rate(double t0, double t1) const {
  if (t1 < t0) std::swap(t0, t1);
  double f;
  const std::int64_t k0 = std::max<std::int64_t>(0, locate(t0, f));
  const std::int64_t k1 = std::min(n_ - 1, locate(t1, f));
  double m = 0.0;  // the flat parts before 0 and after the horizon
  for (std::int64_t k = k0; k <= k1; ++k) {
    double a, b;
    segment(k, a, b);
    m = std::max(m, std::fabs(b - a) / p_.dt);
  }
  return m;
}

std::string OuDelay::describe() const {
  std::ostringstream s;
  s << "ou mean " << p_.mean << " s, sigma " << p_.sigma << " s, tau " << p_.tau
    << " s, clamped to [" << p_.min << ", " << p_.max << "] s, grid " << p_.dt << " s, seed "
    << p_.seed;
  return s.str();
}

}  // namespace teleop::delay
