#include "teleop/control/fuzzy_system.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace teleop::control {

namespace {
constexpr double kExpMinus2 = 0.1353352832366127;  // e^{-2}
}

FuzzyInput::FuzzyInput(int sets, double lo, double hi) : n_(sets), lo_(lo), hi_(hi) {
  if (sets < 2) throw std::invalid_argument("an FLS input needs at least 2 sets");
  if (!(hi > lo)) throw std::invalid_argument("an FLS input range needs hi > lo");
  sigma_ = (hi - lo) / (sets - 1);
  inv_sigma_ = 1.0 / sigma_;
}

double FuzzyInput::memberships(double x, double* mu) const noexcept {
  const double xc = std::clamp(x, lo_, hi_);
  const double u = (xc - lo_) * inv_sigma_;  // in [0, N−1]
  // NaN survives the clamp; it must not become an index (it propagates to μ instead).
  const int i0 = u >= 0.0 ? std::min(static_cast<int>(u + 0.5), n_ - 1) : 0;
  const double d = u - i0;  // in [−0.5, 0.5]
  mu[i0] = std::exp(-d * d);
  double up = std::exp(2.0 * d - 1.0);  // μ_{i0+1}/μ_{i0}
  double dn = std::exp(-2.0 * d - 1.0);  // μ_{i0−1}/μ_{i0}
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
      mv_(static_cast<size_t>(n_)),
      mq_(static_cast<size_t>(n_)) {}

double FuzzyCompensator::apply(double* theta, double velocity, double position,
                               double gain_e) noexcept {
  // ξ_r = μ_v,i μ_q,j / (Σμ_v Σμ_q): one division for the output and the update.
  const double inv = 1.0 / (vel_.memberships(velocity, mv_.data()) *
                            pos_.memberships(position, mq_.data()));
  const double g = gain_e * inv;
  double out = 0.0;
  for (int i = 0; i < n_; ++i) {
    double* row = theta + static_cast<size_t>(i) * n_;
    double acc = 0.0;
    for (int j = 0; j < n_; ++j) acc += row[j] * mq_[static_cast<size_t>(j)];
    out += mv_[static_cast<size_t>(i)] * acc;
    // Θ_r ← Θ_r + h (Γ ξ_r e − σ Θ_r), after the output has used the old Θ.
    const double gi = g * mv_[static_cast<size_t>(i)];
    for (int j = 0; j < n_; ++j) row[j] = decay_ * row[j] + gi * mq_[static_cast<size_t>(j)];
  }
  return out * inv;
}

void FuzzyCompensator::step(const Vector& qd_remote, const Vector& q_remote,
                            const Vector& qd_local, const Vector& q_local, const Vector& error,
                            double h, Vector& xi_hat) noexcept {
  decay_ = 1.0 - h * p_.leakage;
  for (int k = 0; k < dof_; ++k) {
    double* t1 = theta_.data() + (static_cast<size_t>(k) * 2) * rules_;
    double* t2 = t1 + rules_;
    xi_hat[k] = apply(t1, qd_remote[k], q_remote[k], h * p_.gamma1 * error[k]) +
                apply(t2, qd_local[k], q_local[k], h * p_.gamma2 * error[k]);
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
