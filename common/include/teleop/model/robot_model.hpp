#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

namespace teleop::model {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
/// The translational Jacobian of the tool point: 3 × dof (planar arms: the z row is zero).
using Jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic>;

/// A serial arm: M(q) q̈ + C(q,q̇) q̇ + G(q) = τ (docs/models.md §1–3). The planar arms
/// (planar2, planar) move in the vertical x–y plane (z = 0); a spatial arm from URDF
/// (KdlChain, docs/models.md §8) anywhere in its base frame.
///
/// Two ways to use it:
///  * the tick API, `update(q, q̇)` then the const queries: allocation-free, shares the
///    trigonometry between gravity, kinematics and forward dynamics of one state. It
///    keeps a cache, so one instance belongs to one endpoint (not shared across threads);
///  * the analysis API (mass_matrix, coriolis_matrix, …): allocates, for tests and tools.
///
/// Units: rad, rad/s, N·m, m, N. Planar arms: q = 0 points the arm straight up (+y);
/// positive joint angles turn the arm towards +x (clockwise seen from +z). Task-space
/// vectors are 3-D in the base frame for every model.
class RobotModel {
 public:
  virtual ~RobotModel() = default;

  virtual int dof() const noexcept = 0;
  virtual std::string name() const = 0;
  /// A fresh instance with the same parameters and its own cache.
  virtual std::unique_ptr<RobotModel> clone() const = 0;

  // ---- tick API (noexcept, no allocation; vectors sized dof()) ----
  /// Sets the state every query below refers to.
  virtual void update(const Vector& q, const Vector& qd) noexcept = 0;
  /// G(q) = ∂U/∂q at the updated q.
  virtual void gravity(Vector& g) const noexcept = 0;
  /// End-effector (tool point) position and velocity (m, m/s) at the updated state.
  virtual Vector3 ee_position() const noexcept = 0;
  virtual Vector3 ee_velocity() const noexcept = 0;
  /// tau = J(q)ᵀ f for a Cartesian force f (N) at the end effector.
  virtual void jacobian_transpose_times(const Vector3& f, Vector& tau) const noexcept = 0;
  /// q̈ = M⁻¹ (τ − C q̇ − G) at the updated state.
  virtual void forward_dynamics(const Vector& tau, Vector& qdd) noexcept = 0;

  // ---- analysis API (allocates; for tests, checks and tools) ----
  virtual Matrix mass_matrix(const Vector& q) const = 0;
  /// The C(q,q̇) with Ṁ − 2C skew-symmetric (docs/models.md §2, §3).
  virtual Matrix coriolis_matrix(const Vector& q, const Vector& qd) const = 0;
  virtual double potential_energy(const Vector& q) const = 0;

  Vector gravity_at(const Vector& q);
  Vector3 forward_kinematics(const Vector& q);
  Jacobian jacobian(const Vector& q);
  Vector forward_dynamics_at(const Vector& q, const Vector& qd, const Vector& tau);
  double kinetic_energy(const Vector& q, const Vector& qd) const;
};

}  // namespace teleop::model
