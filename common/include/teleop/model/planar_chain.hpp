#pragma once

#include <array>
#include <vector>

#include "teleop/model/planar2.hpp"
#include "teleop/model/robot_model.hpp"
#include "teleop/model/trig.hpp"

namespace teleop::model {

/// An n-link planar arm (n ≥ 1) with the mass model of `planar2`: point mass m_i at the
/// end of link i and a rotational inertia I_i turning with the link's absolute angle.
/// For n = 2 it is the same arm as Planar2 (tests check M, C, G, J and q̈ agree).
///
/// The tick API is O(n): gravity from suffix sums, forward dynamics with the articulated
/// body algorithm (Featherstone) in planar spatial vectors (ω, v_x, v_y) expressed in the
/// base frame. The analysis API builds M and C from the bodies' Jacobians (O(n³)).
class PlanarChain final : public RobotModel {
 public:
  explicit PlanarChain(const PlanarParams& p);

  int dof() const noexcept override { return n_; }
  std::string name() const override { return "planar"; }
  std::unique_ptr<RobotModel> clone() const override;

  void update(const Vector& q, const Vector& qd) noexcept override {
    update_raw(q.data(), qd.data());
  }
  void gravity(Vector& g) const noexcept override { gravity_raw(g.data()); }
  Vector3 ee_position() const noexcept override;
  Vector3 ee_velocity() const noexcept override;
  void jacobian_transpose_times(const Vector3& f, Vector& tau) const noexcept override {
    jt_raw(f[0], f[1], tau.data());
  }
  void forward_dynamics(const Vector& tau, Vector& qdd) noexcept override {
    forward_dynamics_raw(tau.data(), qdd.data());
  }

  // The tick operations on raw arrays of n (see Planar2).
  void update_raw(const double* q, const double* qd) noexcept;
  void gravity_raw(double* g) const noexcept;
  void jt_raw(double fx, double fy, double* tau) const noexcept;
  void forward_dynamics_raw(const double* tau, double* qdd) noexcept;

  Matrix mass_matrix(const Vector& q) const override;
  Matrix coriolis_matrix(const Vector& q, const Vector& qd) const override;
  double potential_energy(const Vector& q) const override;

 private:
  using V3 = std::array<double, 3>;
  using M3 = std::array<double, 9>;  // row-major, symmetric

  struct Link {  // per-link cache, sized once
    AngleTrig trig;
    double s = 0, c = 1;  // sin/cos of the absolute angle θ_i = q_1 + … + q_i
    double w = 0;         // θ̇_i
    Vector2 o{0, 0};      // joint i position (base of link i)
    Vector2 e{0, 0};      // link end: point mass i, and joint i+1
    V3 S{}, cbias{}, U{}, pA{};
    M3 IA{};
    double D = 1, u = 0;
  };

  // Analysis helpers: positions of joints and link ends for a given q.
  void positions(const Vector& q, std::vector<Vector2>& o, std::vector<Vector2>& e) const;

  PlanarParams p_;
  int n_;
  std::vector<Link> links_;
  Vector qd_;
};

}  // namespace teleop::model
