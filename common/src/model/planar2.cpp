#include "teleop/model/planar2.hpp"

#include <cmath>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::model {

Planar2::Planar2(const PlanarParams& p) : p_(p) {
  if (p.m.size() != 2 || p.l.size() != 2 || p.I.size() != 2)
    throw InputError("planar2 needs m, l and I of length 2");
  const double m1 = p.m[0], m2 = p.m[1], l1 = p.l[0], l2 = p.l[1];
  a_ = p.I[0] + p.I[1] + (m1 + m2) * l1 * l1 + m2 * l2 * l2;
  b_ = m2 * l1 * l2;
  c_ = p.I[1] + m2 * l2 * l2;
  g1_ = (m1 + m2) * p.gravity * l1;
  g2_ = m2 * p.gravity * l2;
  l1_ = l1;
  det0_ = a_ * c_ - c_ * c_;
  b2_ = b_ * b_;
  l2_ = l2;
}

std::unique_ptr<RobotModel> Planar2::clone() const { return std::make_unique<Planar2>(p_); }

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
