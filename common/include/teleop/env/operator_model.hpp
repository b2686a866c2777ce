#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "teleop/model/trig.hpp"

namespace teleop::env {

using Vector = Eigen::VectorXd;

/// A joint-space reference trajectory q_ref(t) (rad) the operator model tracks.
class Reference {
 public:
  virtual ~Reference() = default;
  /// Writes q_ref(t) to q_ref[0..dof).
  virtual void eval(double t, double* q_ref) noexcept = 0;
  /// q_ref at t0 + j·step for j = 0 … count−1, row j at out[j·dof()]: the RK4 stage
  /// times of one control period. The default calls eval() count times.
  virtual void eval_grid(double t0, double step, int count, double* out) noexcept {
    for (int j = 0; j < count; ++j) eval(t0 + j * step, out + static_cast<long>(j) * dof());
  }
  virtual int dof() const noexcept = 0;
  virtual std::unique_ptr<Reference> clone() const = 0;
};

/// q_ref(t) = offset + amplitude ⊙ sin(ω t)   (docs/models.md §5).
class SineReference final : public Reference {
 public:
  SineReference(Vector offset, Vector amplitude, double omega)
      : offset_(std::move(offset)), amplitude_(std::move(amplitude)), omega_(omega) {}
  void eval(double t, double* q_ref) noexcept override {
    double s, c;
    trig_.eval(omega_ * t, s, c);
    for (Eigen::Index i = 0; i < offset_.size(); ++i) q_ref[i] = offset_[i] + amplitude_[i] * s;
  }
  /// sin ω(t0 + j·step) by rotating sin/cos of ω t0 by ω·step: one short polynomial and
  /// count − 1 rotations instead of count evaluations (a few ulp over a control period).
  void eval_grid(double t0, double step, int count, double* out) noexcept override;
  int dof() const noexcept override { return static_cast<int>(offset_.size()); }
  std::unique_ptr<Reference> clone() const override {
    return std::make_unique<SineReference>(offset_, amplitude_, omega_);
  }

 private:
  Vector offset_, amplitude_;
  double omega_;
  model::AngleTrig trig_;
  double grid_step_ = 0.0, rot_s_ = 0.0, rot_c_ = 1.0;  // sin/cos of ω·grid_step_
};

/// A recorded trajectory: rows (t, q_ref_1 … q_ref_n), linear interpolation between rows,
/// held at the first and last row outside the recording.
class ReplayReference final : public Reference {
 public:
  /// times strictly increasing, values[k] of size n.
  ReplayReference(std::vector<double> times, std::vector<Vector> values);
  /// Reads a CSV with a header line; throws InputError (exit 2) naming file and line.
  static std::unique_ptr<ReplayReference> from_csv(const std::string& path, int dof);
  void eval(double t, double* q_ref) noexcept override;
  int dof() const noexcept override { return static_cast<int>(values_.front().size()); }
  std::unique_ptr<Reference> clone() const override {
    return std::make_unique<ReplayReference>(times_, values_);
  }

 private:
  std::vector<double> times_;
  std::vector<Vector> values_;
  size_t cursor_ = 0;  // last segment used: time moves forward, so lookups are O(1)
};

struct ImpedanceParams {
  double K = 0.0;  // N·m/rad
  double B = 0.0;  // N·m·s/rad
};

/// The operator's hand as an impedance around a reference: τ_h = K (q_ref(t) − q) − B q̇
/// (docs/models.md §5; the paper leaves its operator undefined, this is the project's choice).
class ImpedanceOperator {
 public:
  ImpedanceOperator(const ImpedanceParams& p, std::unique_ptr<Reference> ref)
      : p_(p), ref_(std::move(ref)), q_ref_(Vector::Zero(ref_->dof())) {}
  ImpedanceOperator(const ImpedanceOperator& o)
      : p_(o.p_), ref_(o.ref_->clone()), q_ref_(o.q_ref_) {}
  void torque(double t, const Vector& q, const Vector& qd, Vector& tau) noexcept {
    tau.setZero();
    add_torque(t, q.data(), qd.data(), tau.data());
  }
  /// tau[i] += τ_h,i for joint arrays of dof().
  void add_torque(double t, const double* q, const double* qd, double* tau) noexcept {
    ref_->eval(t, q_ref_.data());
    for (Eigen::Index i = 0; i < q_ref_.size(); ++i)
      tau[i] += p_.K * (q_ref_[i] - q[i]) - p_.B * qd[i];
  }
  const Vector& last_reference() const noexcept { return q_ref_; }
  const ImpedanceParams& params() const noexcept { return p_; }
  Reference& reference() noexcept { return *ref_; }

 private:
  ImpedanceParams p_;
  std::unique_ptr<Reference> ref_;
  Vector q_ref_;
};

}  // namespace teleop::env
