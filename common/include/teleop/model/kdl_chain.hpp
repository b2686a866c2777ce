#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "teleop/model/robot_model.hpp"
#include "teleop/util/error.hpp"

namespace teleop::model {

/// What a spatial arm is read from (docs/models.md §8; docs/config.md, `robot.model = "urdf"`).
struct UrdfParams {
  std::string file;       // the URDF document
  std::string base_link;  // the chain's root: the base frame of q, x and gravity
  std::string tool_link;  // the chain's tip: its origin is the tool point (ee_position)
  /// Viscous joint damping (N·m·s/rad), one per moving joint; empty: each joint's
  /// <dynamics damping> of the URDF (0 where it has none).
  Vector damping;
  Vector3 gravity{0.0, 0.0, -9.81};  // m/s², in the base frame
};

/// A URDF element the model cannot be built from: `element()` names it (a file, a link or a
/// joint, e.g. `link "panda_link3"`); what() says element and reason.
/// Bad input: exit 2 (util/error.hpp).
class UrdfError : public InputError {
 public:
  UrdfError(std::string element, const std::string& reason)
      : InputError(element + ": " + reason), element_(std::move(element)) {}
  const std::string& element() const noexcept { return element_; }

 private:
  std::string element_;
};

/// A serial arm from a URDF chain, with Orocos KDL's recursive solvers (docs/models.md §8):
/// M(q) by the composite-rigid-body recursion (ChainDynParam::JntToMass), C(q,q̇)q̇ and G(q)
/// by recursive Newton–Euler (ChainIdSolver_RNE), the tool point's position and velocity
/// (ChainFkSolverVel_recursive) and Jᵀ f from the joints' axes (an O(n) recursion of its
/// own: KDL 1.5's ChainJntToJacSolver allocates on every call), the forward dynamics
/// q̈ = M⁻¹(τ − C q̇ − G − D q̇) with a Cholesky factorisation of M and D the joint damping.
///
/// Every KDL solver, joint array and matrix is allocated at construction: the tick API does
/// not allocate (tests/system/test_kdl.cpp counts). `update()` only stores the state; each term is
/// computed when first asked for at that state and cached (kinematics are shared between
/// ee_position, ee_velocity and the Jacobian).
///
/// The model checks the URDF when built: it throws UrdfError naming the file (unreadable,
/// larger than kMaxUrdfBytes, not a URDF, not a tree), a link (missing, an <inertial> out of
/// its ranges, no chain from base to tool) or a joint (closing a loop, moving no mass, a type
/// other than revolute, continuous, prismatic or fixed); urdf_check.hpp lists the checks.
class KdlChain final : public RobotModel {
 public:
  explicit KdlChain(const UrdfParams& p);
  ~KdlChain() override;

  int dof() const noexcept override { return n_; }
  std::string name() const override { return "urdf"; }
  std::unique_ptr<RobotModel> clone() const override;
  const UrdfParams& params() const noexcept { return p_; }
  /// The joint damping in use (N·m·s/rad).
  const Vector& damping() const noexcept { return damping_; }
  /// The moving joints' names, base to tool.
  const std::vector<std::string>& joint_names() const noexcept { return joint_names_; }
  /// Each moving joint's <limit effort> (N·m; N for a prismatic joint): its actuator's
  /// torque limit (docs/models.md §7); +inf where the URDF gives none (a continuous joint
  /// without <limit>).
  const Vector& effort_limits() const noexcept { return effort_; }
  /// An upper bound of |G_i(q)| over every q (N·m): |g| Σ_j m_j r_ij, r_ij a bound of body
  /// j's centre of mass's distance from joint i's axis along the chain (the segments'
  /// lengths added); |g| Σ_j m_j for a prismatic joint, +inf for a joint with a prismatic
  /// joint beyond it. For the integrator's torque limits (sim/plant_stepper.cpp).
  Vector gravity_bound() const;

  void update(const Vector& q, const Vector& qd) noexcept override {
    update_raw(q.data(), qd.data());
  }
  void gravity(Vector& g) const noexcept override { gravity_raw(g.data()); }
  Vector3 ee_position() const noexcept override;
  Vector3 ee_velocity() const noexcept override;
  void jacobian_transpose_times(const Vector3& f, Vector& tau) const noexcept override {
    jt_raw(f[0], f[1], f[2], tau.data());
  }
  void forward_dynamics(const Vector& tau, Vector& qdd) noexcept override {
    forward_dynamics_raw(tau.data(), qdd.data());
  }

  // The tick operations on raw arrays of dof() (the integrator's, plant_stepper.cpp).
  void update_raw(const double* q, const double* qd) noexcept;
  void gravity_raw(double* g) const noexcept;
  void jt_raw(double fx, double fy, double fz, double* tau) const noexcept;
  void forward_dynamics_raw(const double* tau, double* qdd) noexcept;
  /// q̈ = M⁻¹(τ_c − C q̇ − D q̇): the forward dynamics of a torque τ_c = τ − G(q) from which
  /// the gravity torque has been taken out. When τ holds the exact gravity compensation
  /// +G(q) (every controller here, docs/controllers.md §1), the plant's −G and it cancel and
  /// neither needs computing: the integrator uses this (docs/models.md §8, "Cost").
  void forward_dynamics_without_gravity_raw(const double* tau_c, double* qdd) noexcept;

  Matrix mass_matrix(const Vector& q) const override;
  /// The Christoffel C(q,q̇) (Ṁ − 2C skew-symmetric), column j = b(e_j, q̇) from the
  /// bilinear form of h(q,q̇) = C q̇ by polarisation: b(u,w) = ¼(h(u+w) − h(u−w)).
  Matrix coriolis_matrix(const Vector& q, const Vector& qd) const override;
  double potential_energy(const Vector& q) const override;
  /// C(q,q̇) q̇ (N·m) by one Newton–Euler pass.
  Vector coriolis_vector(const Vector& q, const Vector& qd) const;
  /// The 6 × dof Jacobian (linear rows first, then angular) of the tool frame, at the
  /// tool point, in the base frame.
  Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian6(const Vector& q) const;
  /// The tool frame's pose: position (m) and rotation matrix, in the base frame.
  void tool_pose(const Vector& q, Vector3& position, Eigen::Matrix3d& rotation) const;
  /// Inverse kinematics of the tool pose (position, rotation) from `seed` by KDL's
  /// Levenberg–Marquardt solver (ChainIkSolverPos_LMA, orientation weighted 0.1 against
  /// position): q of the pose nearest the seed's. Returns the position error left (m);
  /// the orientation error is returned in `angle_error` (rad) when given.
  double inverse_kinematics(const Vector3& position, const Eigen::Matrix3d& rotation,
                            const Vector& seed, Vector& q, double* angle_error = nullptr) const;

 private:
  KdlChain(const KdlChain& other);  // clone(): the same chain, no second parse
  struct Impl;
  UrdfParams p_;
  std::unique_ptr<Impl> impl_;
  int n_ = 0;
  Vector damping_;
  Vector effort_;
  std::vector<std::string> joint_names_;
};

}  // namespace teleop::model
