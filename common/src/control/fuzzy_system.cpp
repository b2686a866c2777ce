#include "teleop/control/fuzzy_system.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "teleop/util/error.hpp"
#include "teleop/util/hot_clones.hpp"

namespace teleop::control {

namespace {
constexpr double kExpMinus2 = 0.1353352832366127;  // e^{-2}
}

FuzzyInput::FuzzyInput(int sets, double lo, double hi) : n_(sets), lo_(lo), hi_(hi) {
  if (sets < 2) throw InputError("an FLS input needs at least 2 sets");
  if (!(hi > lo)) throw InputError("an FLS input range needs hi > lo");
  sigma_ = (hi - lo) / (sets - 1);
  inv_sigma_ = 1.0 / sigma_;
}

double FuzzyInput::memberships(double x, double* mu) const noexcept {
  const double xc = std::clamp(x, lo_, hi_);
  const double u = (xc - lo_) * inv_sigma_;  // in [0, N−1]
  // NaN survives the clamp; it must not become an index (it propagates to μ instead).
  // u >= 0 where it is cast, so (int)(u + 0.5) rounds correctly (half up), without a call
  // to lround in the FLS's inner loop.
  // NOLINTNEXTLINE(bugprone-incorrect-roundings)
  const int i0 = u >= 0.0 ? std::min(static_cast<int>(u + 0.5), n_ - 1) : 0;
  const double d = u - i0;  // in [−0.5, 0.5]
  mu[i0] = std::exp(-d * d);
  double up = std::exp(2.0 * d - 1.0);  // μ_{i0+1}/μ_{i0}
  double dn = kExpMinus2 / up;          // μ_{i0−1}/μ_{i0} = exp(−2d − 1), one exp() less
  double sum = mu[i0];
  for (int i = i0 + 1; i < n_; ++i) {
    mu[i] = mu[i - 1] * up;
    up *= kExpMinus2;
    sum += mu[i];
  }
  for (int i = i0 - 1; i >= 0; --i) {
    mu[i] = mu[i + 1] * dn;
    dn *= kExpMinus2;
    sum += mu[i];
  }
  return sum;
}

void FuzzyInput::normalized(double x, double* mu) const noexcept {
  const double inv = 1.0 / memberships(x, mu);
  for (int i = 0; i < n_; ++i) mu[i] *= inv;
}

void FuzzyInput::memberships_direct(double x, double* mu) const noexcept {
  const double xc = std::clamp(x, lo_, hi_);
  for (int i = 0; i < n_; ++i) {
    const double z = (xc - (lo_ + i * sigma_)) / sigma_;
    mu[i] = std::exp(-z * z);
  }
}

FuzzyCompensator::FuzzyCompensator(int dof, const FlsParams& p)
    : dof_(dof),
      p_(p),
      vel_(p.sets_per_input, p.velocity_lo, p.velocity_hi),
      pos_(p.sets_per_input, p.position_lo, p.position_hi),
      n_(p.sets_per_input),
      rules_(p.sets_per_input * p.sets_per_input),
      theta_(static_cast<size_t>(dof) * 2 * static_cast<size_t>(rules_), 0.0),
      mu_(static_cast<size_t>(dof) * 4 * static_cast<size_t>(n_)),
      inv_sum_(static_cast<size_t>(dof) * 2),
      w_(static_cast<size_t>(rules_)) {}

namespace {

/// One system's output and Θ update (FuzzyCompensator::apply) for N sets per input; N = 0:
/// the count n known at run time only. With N fixed the compiler unrolls the rule loops.
template <int N>
TELEOP_HOT_CLONES double apply_rules(double* __restrict th, const double* __restrict mv,
                                     const double* __restrict mq, double* __restrict w, int n,
                                     double inv, double g, double decay) noexcept {
  if constexpr (N > 0) n = N;
  const int rules = n * n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) w[i * n + j] = mv[i] * mq[j];
  // Over the rules two at a time (SSE2 lanes) with four partial sums of the output, which
  // keeps the sum's dependency chain short. The output uses Θ before the update
  // Θ_r ← Θ_r + h (Γ ξ_r e − σ Θ_r) = decay Θ_r + g w_r.
  typedef double v2 __attribute__((vector_size(16)));
  const v2 dec{decay, decay}, gg{g, g};
  v2 acc0{0.0, 0.0}, acc1{0.0, 0.0};
  int r = 0;
  for (; r + 4 <= rules; r += 4) {
    v2 t0, t1, w0, w1;
    std::memcpy(&t0, th + r, sizeof t0);
    std::memcpy(&t1, th + r + 2, sizeof t1);
    std::memcpy(&w0, w + r, sizeof w0);
    std::memcpy(&w1, w + r + 2, sizeof w1);
    acc0 += t0 * w0;
    acc1 += t1 * w1;
    t0 = dec * t0 + gg * w0;
    t1 = dec * t1 + gg * w1;
    std::memcpy(th + r, &t0, sizeof t0);
    std::memcpy(th + r + 2, &t1, sizeof t1);
  }
  double out = (acc0[0] + acc1[0]) + (acc0[1] + acc1[1]);
  for (; r < rules; ++r) {
    out += th[r] * w[r];
    th[r] = decay * th[r] + g * w[r];
  }
  return out * inv;
}

}  // namespace

double FuzzyCompensator::apply(double* theta, const double* mv, const double* mq, double inv,
                               double gain_e) noexcept {
  const double g = gain_e * inv;
  double* w = w_.data();
  switch (n_) {
    case 3:
      return apply_rules<3>(theta, mv, mq, w, n_, inv, g, decay_);
    case 5:
      return apply_rules<5>(theta, mv, mq, w, n_, inv, g, decay_);
    case 7:
      return apply_rules<7>(theta, mv, mq, w, n_, inv, g, decay_);
    case 9:
      return apply_rules<9>(theta, mv, mq, w, n_, inv, g, decay_);
    default:
      return apply_rules<0>(theta, mv, mq, w, n_, inv, g, decay_);
  }
}

void FuzzyCompensator::adaptation_error(double eta, const Vector& q, const Vector& qd,
                                         const Vector& q_rx, const Vector& qd_rx,
                                         Vector& e) const noexcept {
  if (p_.law == AdaptationLaw::kTracking)
    e = (eta * qd_rx - qd) + p_.lambda * (q_rx - q);
  else
    e = -qd;
}

bool FuzzyCompensator::accepts(const FlsMemberships& m) const noexcept {
  return m.valid && m.sets == n_ && m.key[0] == p_.velocity_lo && m.key[1] == p_.velocity_hi &&
         m.key[2] == p_.position_lo && m.key[3] == p_.position_hi &&
         m.values.size() == static_cast<size_t>(dof_) * (2 * static_cast<size_t>(n_) + 1);
}

void FuzzyCompensator::step(const Vector& qd_remote, const Vector& q_remote, const Vector& qd_local,
                            const Vector& q_local, const Vector& error, double h, Vector& xi_hat,
                            const FlsMemberships* remote_cached,
                            FlsMemberships* local_out) noexcept {
  decay_ = 1.0 - h * p_.leakage;
  const size_t n = static_cast<size_t>(n_);
  const size_t stride = 2 * n + 1;  // FlsMemberships layout per joint
  const bool have_remote = remote_cached && accepts(*remote_cached);
  // All memberships first: independent exp() chains that the CPU overlaps, instead of one
  // system's memberships, then its rules, then the next system's.
  for (int k = 0; k < dof_; ++k) {
    double* mu = mu_.data() + static_cast<size_t>(k) * 4 * n;
    // ξ_r = μ_v,i μ_q,j / (Σμ_v Σμ_q): one division for the output and the update.
    if (!have_remote)
      inv_sum_[2 * k] =
          1.0 / (vel_.memberships(qd_remote[k], mu) * pos_.memberships(q_remote[k], mu + n));
    inv_sum_[2 * k + 1] = 1.0 / (vel_.memberships(qd_local[k], mu + 2 * n) *
                                 pos_.memberships(q_local[k], mu + 3 * n));
  }
  for (int k = 0; k < dof_; ++k) {
    const double* mu = mu_.data() + static_cast<size_t>(k) * 4 * n;
    const double* remote = mu;
    double inv_remote = inv_sum_[2 * k];
    if (have_remote) {
      remote = remote_cached->values.data() + static_cast<size_t>(k) * stride;
      inv_remote = remote[2 * n];
    }
    double* t1 = theta_.data() + (static_cast<size_t>(k) * 2) * rules_;
    double* t2 = t1 + rules_;
    xi_hat[k] = apply(t1, remote, remote + n, inv_remote, h * p_.gamma1 * error[k]) +
                apply(t2, mu + 2 * n, mu + 3 * n, inv_sum_[2 * k + 1], h * p_.gamma2 * error[k]);
  }
  if (local_out && local_out->values.size() == static_cast<size_t>(dof_) * stride) {
    for (int k = 0; k < dof_; ++k) {
      const double* mu = mu_.data() + static_cast<size_t>(k) * 4 * n;
      double* out = local_out->values.data() + static_cast<size_t>(k) * stride;
      std::memcpy(out, mu + 2 * n, 2 * n * sizeof(double));
      out[2 * n] = inv_sum_[2 * k + 1];
    }
    local_out->valid = true;
    local_out->sets = n_;
    local_out->key[0] = p_.velocity_lo;
    local_out->key[1] = p_.velocity_hi;
    local_out->key[2] = p_.position_lo;
    local_out->key[3] = p_.position_hi;
  }
}

void FuzzyCompensator::basis(double velocity, double position, double* xi) const {
  std::vector<double> mv(static_cast<size_t>(n_)), mq(static_cast<size_t>(n_));
  vel_.normalized(velocity, mv.data());
  pos_.normalized(position, mq.data());
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j)
      xi[i * n_ + j] = mv[static_cast<size_t>(i)] * mq[static_cast<size_t>(j)];
}

}  // namespace teleop::control
