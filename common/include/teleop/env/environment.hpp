#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>

namespace teleop::env {

using Vector3 = Eigen::Vector3d;

/// What the follower touches. F_e is the force the follower exerts on the environment
/// (the environment pushes back with −F_e); docs/models.md §1 and §4.
class Environment {
 public:
  virtual ~Environment() = default;
  /// Magnitude of F_e along direction() (N) for end-effector position x (m), velocity xd:
  /// the normal force, what the force sensor measures.
  virtual double force(const Vector3& x, const Vector3& xd) const noexcept = 0;
  /// Unit vector of the normal force's line of action in the base frame.
  virtual Vector3 direction() const noexcept = 0;
  /// Penetration p and its rate (m, m/s); p < 0 is free space.
  virtual void penetration(const Vector3& x, const Vector3& xd, double& p,
                           double& pd) const noexcept = 0;
  /// The whole force F_e the follower exerts (N, base frame): force()·direction() plus,
  /// for a surface with friction, the tangential part. The plant feels −F_e through Jᵀ.
  virtual Vector3 force_vector(const Vector3& x, const Vector3& xd) const noexcept {
    return force(x, xd) * direction();
  }
};

struct WallParams {
  int axis = 0;           // 0 = x, 1 = y, 2 = z
  double position = 0.0;  // m
  double K = 0.0;         // N/m
  double B = 0.0;         // N·s/m
};

/// A plane normal to Cartesian axis `axis` at `position` (paper eq. 20): for p ≥ 0,
/// F = K p + B ṗ, no clamping (as the paper), else 0. Also used to compute the leader
/// side of the energy comparison (docs/simulation.md §4).
class Wall final : public Environment {
 public:
  explicit Wall(const WallParams& p) : p_(p) {}
  double force(const Vector3& x, const Vector3& xd) const noexcept override {
    double p, pd;
    penetration(x, xd, p, pd);
    return p >= 0.0 ? p_.K * p + p_.B * pd : 0.0;
  }
  Vector3 direction() const noexcept override { return Vector3::Unit(p_.axis); }
  void penetration(const Vector3& x, const Vector3& xd, double& p,
                   double& pd) const noexcept override {
    p = x[p_.axis] - p_.position;
    pd = xd[p_.axis];
  }
  const WallParams& params() const { return p_; }

 private:
  WallParams p_;
};

/// Free space: no contact ever.
class FreeSpace final : public Environment {
 public:
  double force(const Vector3&, const Vector3&) const noexcept override { return 0.0; }
  Vector3 direction() const noexcept override { return Vector3::UnitX(); }
  void penetration(const Vector3&, const Vector3&, double& p, double& pd) const noexcept override {
    p = -1.0;
    pd = 0.0;
  }
};

struct PlaneParams {
  Vector3 normal{0.0, 0.0, 1.0};  // unit, out of the surface into free space
  Vector3 point{0.0, 0.0, 0.0};   // a point of the surface (m, base frame)
  double K = 0.0;                 // N/m
  double B = 0.0;                 // N·s/m
  double mu = 0.0;                // Coulomb friction coefficient along the plane
  double slip_velocity = 1e-3;    // m/s: the Coulomb law's regularisation
  double viscous = 0.0;           // N·s/m: viscous friction along the plane
};

/// A plane surface in task space (the plate of the cutting experiment, docs/models.md §9):
/// penetration p = −n·(x − x₀), normal force F_n = max(0, K p + B ṗ) for p ≥ 0 (a surface
/// pushes, it never pulls), acting along −n; friction along the plane opposes the tool's
/// sliding velocity v_t = ẋ − (n·ẋ) n:
///   F_t = (μ F_n / √(|v_t|² + v_s²) + b_t) v_t   (the force the tool exerts on the plate),
/// a Coulomb law regularised below the slip velocity v_s plus viscous friction b_t.
class Plane final : public Environment {
 public:
  explicit Plane(const PlaneParams& p) : p_(p) { p_.normal.normalize(); }
  double force(const Vector3& x, const Vector3& xd) const noexcept override {
    double p, pd;
    penetration(x, xd, p, pd);
    if (p < 0.0) return 0.0;
    const double f = p_.K * p + p_.B * pd;
    return f > 0.0 ? f : 0.0;
  }
  Vector3 direction() const noexcept override { return -p_.normal; }
  void penetration(const Vector3& x, const Vector3& xd, double& p,
                   double& pd) const noexcept override {
    p = -p_.normal.dot(x - p_.point);
    pd = -p_.normal.dot(xd);
  }
  Vector3 force_vector(const Vector3& x, const Vector3& xd) const noexcept override {
    const double fn = force(x, xd);
    Vector3 f = fn * direction();
    if (fn > 0.0) {
      const Vector3 vt = xd - p_.normal.dot(xd) * p_.normal;
      const double coulomb =
          p_.mu * fn / std::sqrt(vt.squaredNorm() + p_.slip_velocity * p_.slip_velocity);
      f += (coulomb + p_.viscous) * vt;
    }
    return f;
  }
  const PlaneParams& params() const { return p_; }

 private:
  PlaneParams p_;
};

}  // namespace teleop::env
