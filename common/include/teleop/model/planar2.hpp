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

/// The paper's 2-link arm in the closed form of docs/models.md §2.
///
/// Besides the virtual RobotModel API it has the same tick operations as inline,
/// non-virtual functions on raw arrays (`*_raw`), which the integrator instantiates
/// directly: a stage then costs no virtual call and no dynamic-size vector loop.
class Planar2 final : public RobotModel {
 public:
  explicit Planar2(const PlanarParams& p);

  int dof() const noexcept override { return 2; }
  std::string name() const override { return "planar2"; }
  std::unique_ptr<RobotModel> clone() const override;

  void update(const Vector& q, const Vector& qd) noexcept override {
    update_raw(q.data(), qd.data());
  }
  void gravity(Vector& g) const noexcept override { gravity_raw(g.data()); }
  Vector3 ee_position() const noexcept override {
    return {l1_ * s1_ + l2_ * s12_, l1_ * c1_ + l2_ * c12_, 0.0};
  }
  Vector3 ee_velocity() const noexcept override {
    const double w12 = qd1_ + qd2_;
    return {l1_ * c1_ * qd1_ + l2_ * c12_ * w12, -l1_ * s1_ * qd1_ - l2_ * s12_ * w12, 0.0};
  }
  void jacobian_transpose_times(const Vector3& f, Vector& tau) const noexcept override {
    jt_raw(f[0], f[1], tau.data());
  }
  void forward_dynamics(const Vector& tau, Vector& qdd) noexcept override {
    forward_dynamics_raw(tau.data(), qdd.data());
  }

  Matrix mass_matrix(const Vector& q) const override;
  Matrix coriolis_matrix(const Vector& q, const Vector& qd) const override;
  double potential_energy(const Vector& q) const override;

  /// The constants of the closed form (docs/models.md §2), for integrators that evaluate it
  /// themselves (the batch simulator's two-lane RK4).
  struct Constants {
    double a, b, c;   // inertia constants
    double det0, b2;  // a c − c², b²
    double g1, g2;    // (m1+m2) g l1, m2 g l2
    double l1, l2;
  };
  Constants constants() const noexcept { return {a_, b_, c_, det0_, b2_, g1_, g2_, l1_, l2_}; }

  // ---- the same tick operations on raw arrays of 2 ----
  void update_raw(const double* q, const double* qd) noexcept {
    qd1_ = qd[0];
    qd2_ = qd[1];
    // A tick updates the model several times at one state (measure, control, energy).
    if (q[0] == q1_ && q[1] == q2_) return;
    q1_ = q[0];
    q2_ = q[1];
    t1_.eval(q[0], s1_, c1_);
    t12_.eval(q[0] + q[1], s12_, c12_);
    // q2 = (q1 + q2) − q1 by the difference formulas: no third sin/cos.
    s2_ = s12_ * c1_ - c12_ * s1_;
    c2_ = c12_ * c1_ + s12_ * s1_;
  }
  void gravity_raw(double* g) const noexcept {
    g[0] = -g1_ * s1_ - g2_ * s12_;
    g[1] = -g2_ * s12_;
  }
  /// J = [ l1 c1 + l2 c12    l2 c12 ;  −l1 s1 − l2 s12   −l2 s12 ]   (docs/models.md §2)
  void jt_raw(double fx, double fy, double* tau) const noexcept {
    tau[0] = (l1_ * c1_ + l2_ * c12_) * fx - (l1_ * s1_ + l2_ * s12_) * fy;
    tau[1] = l2_ * c12_ * fx - l2_ * s12_ * fy;
  }
  void forward_dynamics_raw(const double* tau, double* qdd) const noexcept {
    const double bs = b_ * s2_;
    // C q̇ (docs/models.md §2, the corrected row 2) and G.
    const double h0 = -bs * (2.0 * qd1_ * qd2_ + qd2_ * qd2_) + (-g1_ * s1_ - g2_ * s12_);
    const double h1 = bs * qd1_ * qd1_ + (-g2_ * s12_);
    const double m11 = a_ + 2.0 * b_ * c2_, m12 = c_ + b_ * c2_, m22 = c_;
    const double r0 = tau[0] - h0, r1 = tau[1] - h1;
    // det M = (a + 2b c2) c − (c + b c2)² = a c − c² − b² c2²: a shorter dependency chain.
    const double inv_det = 1.0 / (det0_ - b2_ * (c2_ * c2_));
    qdd[0] = (m22 * r0 - m12 * r1) * inv_det;
    qdd[1] = (m11 * r1 - m12 * r0) * inv_det;
  }

 private:
  PlanarParams p_;
  double l1_, l2_;
  double a_, b_, c_;    // docs/models.md §2 inertia constants
  double det0_, b2_;    // a c − c², b²
  double g1_, g2_;      // (m1+m2) g l1 and m2 g l2
  AngleTrig t1_, t12_;  // sin/cos of q1 and q1+q2
  double s1_ = 0, c1_ = 1, s12_ = 0, c12_ = 1, s2_ = 0, c2_ = 1;
  double q1_ = 0, q2_ = 0;  // the angles of the trig above
  double qd1_ = 0, qd2_ = 0;
};

}  // namespace teleop::model
