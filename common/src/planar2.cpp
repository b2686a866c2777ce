#include "teleop/model/planar2.hpp"

#include <cmath>
#include <stdexcept>

namespace teleop::model {

Planar2::Planar2(const PlanarParams& p) : p_(p) {
  if (p.m.size() != 2 || p.l.size() != 2 || p.I.size() != 2)
    throw std::invalid_argument("planar2 needs m, l and I of length 2");
  const double m1 = p.m[0], m2 = p.m[1], l1 = p.l[0], l2 = p.l[1];
  a_ = p.I[0] + p.I[1] + (m1 + m2) * l1 * l1 + m2 * l2 * l2;
  b_ = m2 * l1 * l2;
  c_ = p.I[1] + m2 * l2 * l2;
  g1_ = (m1 + m2) * p.gravity * l1;
  g2_ = m2 * p.gravity * l2;
}

std::unique_ptr<RobotModel> Planar2::clone() const { return std::make_unique<Planar2>(p_); }

void Planar2::update(const Vector& q, const Vector& qd) noexcept {
  t1_.eval(q[0], s1_, c1_);
  t12_.eval(q[0] + q[1], s12_, c12_);
  // q2 = (q1 + q2) − q1 by the difference formulas: no third sin/cos.
  s2_ = s12_ * c1_ - c12_ * s1_;
  c2_ = c12_ * c1_ + s12_ * s1_;
  qd1_ = qd[0];
  qd2_ = qd[1];
}

void Planar2::gravity(Vector& g) const noexcept {
  g[0] = -g1_ * s1_ - g2_ * s12_;
  g[1] = -g2_ * s12_;
}

Vector2 Planar2::ee_position() const noexcept {
  const double l1 = p_.l[0], l2 = p_.l[1];
  return {l1 * s1_ + l2 * s12_, l1 * c1_ + l2 * c12_};
}

Vector2 Planar2::ee_velocity() const noexcept {
  const double l1 = p_.l[0], l2 = p_.l[1];
  const double w12 = qd1_ + qd2_;
  return {l1 * c1_ * qd1_ + l2 * c12_ * w12, -l1 * s1_ * qd1_ - l2 * s12_ * w12};
}

void Planar2::jacobian_transpose_times(const Vector2& f, Vector& tau) const noexcept {
  const double l1 = p_.l[0], l2 = p_.l[1];
  // J = [ l1 c1 + l2 c12    l2 c12 ]
  //     [ −l1 s1 − l2 s12  −l2 s12 ]     (control.md §2)
  tau[0] = (l1 * c1_ + l2 * c12_) * f[0] - (l1 * s1_ + l2 * s12_) * f[1];
  tau[1] = l2 * c12_ * f[0] - l2 * s12_ * f[1];
}

void Planar2::forward_dynamics(const Vector& tau, Vector& qdd) noexcept {
  const double bs = b_ * s2_;
  // C q̇ (control.md §2, fixed row 2) and G.
  const double h0 = -bs * (2.0 * qd1_ * qd2_ + qd2_ * qd2_) + (-g1_ * s1_ - g2_ * s12_);
  const double h1 = bs * qd1_ * qd1_ + (-g2_ * s12_);
  const double m11 = a_ + 2.0 * b_ * c2_, m12 = c_ + b_ * c2_, m22 = c_;
  const double r0 = tau[0] - h0, r1 = tau[1] - h1;
  const double det = m11 * m22 - m12 * m12;
  qdd[0] = (m22 * r0 - m12 * r1) / det;
  qdd[1] = (m11 * r1 - m12 * r0) / det;
}

Matrix Planar2::mass_matrix(const Vector& q) const {
  const double c2 = std::cos(q[1]);
  Matrix m(2, 2);
  m << a_ + 2.0 * b_ * c2, c_ + b_ * c2, c_ + b_ * c2, c_;
  return m;
}

Matrix Planar2::coriolis_matrix(const Vector& q, const Vector& qd) const {
  const double bs = b_ * std::sin(q[1]);
  Matrix c(2, 2);
  c << -bs * qd[1], -bs * (qd[0] + qd[1]), bs * qd[0], 0.0;
  return c;
}

double Planar2::potential_energy(const Vector& q) const {
  const double m1 = p_.m[0], m2 = p_.m[1], l1 = p_.l[0], l2 = p_.l[1];
  const double y1 = l1 * std::cos(q[0]);
  const double y2 = y1 + l2 * std::cos(q[0] + q[1]);
  return p_.gravity * (m1 * y1 + m2 * y2);
}

}  // namespace teleop::model
