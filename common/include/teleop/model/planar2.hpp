#pragma once

#include "teleop/model/robot_model.hpp"
#include "teleop/model/trig.hpp"

namespace teleop::model {

/// Physical parameters of a planar arm: point masses m_i (kg) at the ends of links of
/// length l_i (m), plus rotational link inertias I_i (kg·m²) about the joint axes.
struct PlanarParams {
  Vector m, l, I;
  double gravity = 9.81;  // m/s²
};

/// The paper's 2-link arm in the closed form of control.md §2 (with its fixes).
class Planar2 final : public RobotModel {
 public:
  explicit Planar2(const PlanarParams& p);

  int dof() const noexcept override { return 2; }
  std::string name() const override { return "planar2"; }
  std::unique_ptr<RobotModel> clone() const override;

  void update(const Vector& q, const Vector& qd) noexcept override;
  void gravity(Vector& g) const noexcept override;
  Vector2 ee_position() const noexcept override;
  Vector2 ee_velocity() const noexcept override;
  void jacobian_transpose_times(const Vector2& f, Vector& tau) const noexcept override;
  void forward_dynamics(const Vector& tau, Vector& qdd) noexcept override;

  Matrix mass_matrix(const Vector& q) const override;
  Matrix coriolis_matrix(const Vector& q, const Vector& qd) const override;
  double potential_energy(const Vector& q) const override;

 private:
  PlanarParams p_;
  double a_, b_, c_;           // control.md §2 inertia constants
  double g1_, g2_;             // (m1+m2) g l1 and m2 g l2
  AngleTrig t1_, t12_;         // sin/cos of q1 and q1+q2
  double s1_ = 0, c1_ = 1, s12_ = 0, c12_ = 1, s2_ = 0, c2_ = 1;
  double qd1_ = 0, qd2_ = 0;
};

}  // namespace teleop::model
