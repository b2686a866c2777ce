#include "plant_stepper.hpp"

#include <Eigen/Core>

#include "teleop/model/kdl_chain.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/model/planar_chain.hpp"

namespace teleop::sim::detail {
namespace {

/// Any RobotModel through its virtual API (models other than the two built in).
class VirtualModel {
 public:
  explicit VirtualModel(model::RobotModel& m)
      : m_(m), q_(m.dof()), qd_(m.dof()), v_(m.dof()), w_(m.dof()) {}
  void update_raw(const double* q, const double* qd) noexcept {
    q_ = Eigen::Map<const model::Vector>(q, q_.size());
    qd_ = Eigen::Map<const model::Vector>(qd, qd_.size());
    m_.update(q_, qd_);
  }
  void gravity_raw(double* g) noexcept {
    m_.gravity(v_);
    Eigen::Map<model::Vector>(g, v_.size()) = v_;
  }
  model::Vector3 ee_position() const noexcept { return m_.ee_position(); }
  model::Vector3 ee_velocity() const noexcept { return m_.ee_velocity(); }
  void jt_raw(double fx, double fy, double fz, double* tau) noexcept {
    m_.jacobian_transpose_times(model::Vector3(fx, fy, fz), v_);
    Eigen::Map<model::Vector>(tau, v_.size()) = v_;
  }
  void forward_dynamics_raw(const double* tau, double* qdd) noexcept {
    v_ = Eigen::Map<const model::Vector>(tau, v_.size());
    m_.forward_dynamics(v_, w_);
    Eigen::Map<model::Vector>(qdd, w_.size()) = w_;
  }

 private:
  model::RobotModel& m_;
  model::Vector q_, qd_, v_, w_;
};

/// Joint arrays: fixed size N when the model fixes it, else sized once at construction.
template <int N>
struct Joints {
  explicit Joints(int) {}
  std::array<double, N> a{};
  double* data() noexcept { return a.data(); }
  static constexpr int size() noexcept { return N; }
};
template <>
struct Joints<0> {
  explicit Joints(int n) : a(static_cast<size_t>(n), 0.0) {}
  std::vector<double> a;
  double* data() noexcept { return a.data(); }
  int size() const noexcept { return static_cast<int>(a.size()); }
};

template <class Model, int N>
class Rk4Stepper final : public PlantStepper {
 public:
  Rk4Stepper(Model model, env::ImpedanceOperator* op, const env::Environment* environment,
             double period, int substeps, int n)
      : m_(std::move(model)),
        op_(op),
        env_(environment),
        h_(period),
        substeps_(substeps),
        k_(n),
        g_(n),
        tau_(n),
        qs_(n),
        vs_(n),
        kq_{Joints<N>(n), Joints<N>(n), Joints<N>(n), Joints<N>(n)},
        kv_{Joints<N>(n), Joints<N>(n), Joints<N>(n), Joints<N>(n)} {}

  void integrate(double t, const double* held, double kv, double kp, double* q,
                 double* qd) noexcept override {
    const double dt = h_ / substeps_;
    for (int s = 0; s < substeps_; ++s) {
      const double ts = t + s * dt;
      for (int st = 0; st < 4; ++st) stage(st, ts, dt, held, kv, kp, q, qd);
      combine(dt, q, qd);
    }
  }

  bool integrate_pair(PlantStepper& other, double t, const Inputs& a,
                      const Inputs& b) noexcept override {
    auto* o = dynamic_cast<Rk4Stepper*>(&other);
    if (!o || o->substeps_ != substeps_ || o->h_ != h_) return false;
    // Two independent dependency chains in one loop: the CPU overlaps the stages of the
    // two plants, which a stage's latency-bound chain (trig → M⁻¹ → next stage) leaves idle.
    const double dt = h_ / substeps_;
    for (int s = 0; s < substeps_; ++s) {
      const double ts = t + s * dt;
      for (int st = 0; st < 4; ++st) {
        stage(st, ts, dt, a.held, a.kv, a.kp, a.q, a.qd);
        o->stage(st, ts, dt, b.held, b.kv, b.kp, b.q, b.qd);
      }
      combine(dt, a.q, a.qd);
      o->combine(dt, b.q, b.qd);
    }
    return true;
  }

 private:
  void stage(int st, double ts, double dt, const double* held, double kv, double kp,
             const double* q, const double* qd) noexcept {
    static constexpr double kStage[4] = {0.0, 0.5, 0.5, 1.0};
    const int n = k_.size();
    const double c = kStage[st] * dt;
    double* sq = qs_.data();
    double* sv = vs_.data();
    if (st == 0) {
      for (int i = 0; i < n; ++i) sq[i] = q[i], sv[i] = qd[i];
    } else {
      const double* pq = kq_[st - 1].data();
      const double* pv = kv_[st - 1].data();
      for (int i = 0; i < n; ++i) sq[i] = q[i] + c * pq[i], sv[i] = qd[i] + c * pv[i];
    }
    double* oq = kq_[st].data();
    for (int i = 0; i < n; ++i) oq[i] = sv[i];
    acceleration(ts + c, held, kv, kp, sq, sv, kv_[st].data());
  }

  void combine(double dt, double* q, double* qd) noexcept {
    const int n = k_.size();
    const double w = dt / 6.0;
    const double *q1 = kq_[0].data(), *q2 = kq_[1].data(), *q3 = kq_[2].data(), *q4 = kq_[3].data();
    const double *v1 = kv_[0].data(), *v2 = kv_[1].data(), *v3 = kv_[2].data(), *v4 = kv_[3].data();
    for (int i = 0; i < n; ++i) {
      q[i] += w * (q1[i] + 2.0 * q2[i] + 2.0 * q3[i] + q4[i]);
      qd[i] += w * (v1[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
    }
  }

  void acceleration(double t, const double* held, double kv, double kp, const double* q,
                    const double* qd, double* qdd) noexcept {
    const int n = k_.size();
    m_.update_raw(q, qd);
    double* g = g_.data();
    double* tau = tau_.data();
    m_.gravity_raw(g);
    for (int i = 0; i < n; ++i) tau[i] = held[i] - kv * qd[i] - kp * q[i] + g[i];
    if (op_) {
      op_->add_torque(t, q, qd, tau);  // τ_h
    } else {
      const model::Vector3 fe = env_->force_vector(m_.ee_position(), m_.ee_velocity());
      double* jt = k_.data();
      m_.jt_raw(-fe[0], -fe[1], -fe[2], jt);  // −J_fᵀ F_e
      for (int i = 0; i < n; ++i) tau[i] += jt[i];
    }
    m_.forward_dynamics_raw(tau, qdd);
  }

  Model m_;
  env::ImpedanceOperator* op_;
  const env::Environment* env_;
  double h_;
  int substeps_;
  Joints<N> k_, g_, tau_, qs_, vs_;
  Joints<N> kq_[4], kv_[4];
};

/// A reference to a concrete model, non-virtual calls (the classes are final).
template <class M>
struct Ref {
  M* m;
  void update_raw(const double* q, const double* qd) noexcept { m->update_raw(q, qd); }
  void gravity_raw(double* g) noexcept { m->gravity_raw(g); }
  model::Vector3 ee_position() const noexcept { return m->ee_position(); }
  model::Vector3 ee_velocity() const noexcept { return m->ee_velocity(); }
  void jt_raw(double fx, double fy, double, double* tau) noexcept { m->jt_raw(fx, fy, tau); }
  void forward_dynamics_raw(const double* tau, double* qdd) noexcept {
    m->forward_dynamics_raw(tau, qdd);
  }
};

/// A KdlChain without the terms a stage does not need (docs/models.md §8, "Cost"). The
/// torque a stage builds always carries the exact gravity compensation +G(q) (the class
/// comment of PlantStepper), and the plant subtracts the same G(q): the two cancel, so
/// gravity_raw gives 0 and the forward dynamics leaves G out, q̈ = M⁻¹(τ − G − C q̇ − D q̇)
/// with two Newton–Euler passes fewer. Jᵀ F is computed only when F ≠ 0 (in contact), and
/// the tool's kinematics only when asked for (the follower's contact force).
struct KdlRef {
  model::KdlChain* m;
  int n;
  void update_raw(const double* q, const double* qd) noexcept { m->update_raw(q, qd); }
  void gravity_raw(double* g) noexcept {
    for (int i = 0; i < n; ++i) g[i] = 0.0;
  }
  model::Vector3 ee_position() const noexcept { return m->ee_position(); }
  model::Vector3 ee_velocity() const noexcept { return m->ee_velocity(); }
  void jt_raw(double fx, double fy, double fz, double* tau) noexcept {
    if (fx == 0.0 && fy == 0.0 && fz == 0.0) {
      for (int i = 0; i < n; ++i) tau[i] = 0.0;
      return;
    }
    m->jt_raw(fx, fy, fz, tau);
  }
  void forward_dynamics_raw(const double* tau_c, double* qdd) noexcept {
    m->forward_dynamics_without_gravity_raw(tau_c, qdd);
  }
};

}  // namespace

std::unique_ptr<PlantStepper> make_plant_stepper(model::RobotModel& robot,
                                                 env::ImpedanceOperator* op,
                                                 const env::Environment* environment, double period,
                                                 int substeps) {
  const int n = robot.dof();
  if (auto* p2 = dynamic_cast<model::Planar2*>(&robot)) {
    if (auto fast = make_planar2_stepper(*p2, op, environment, period, substeps)) return fast;
    return std::make_unique<Rk4Stepper<Ref<model::Planar2>, 2>>(Ref<model::Planar2>{p2}, op,
                                                                environment, period, substeps, n);
  }
  if (auto* pc = dynamic_cast<model::PlanarChain*>(&robot))
    return std::make_unique<Rk4Stepper<Ref<model::PlanarChain>, 0>>(
        Ref<model::PlanarChain>{pc}, op, environment, period, substeps, n);
  if (auto* kc = dynamic_cast<model::KdlChain*>(&robot))
    return std::make_unique<Rk4Stepper<KdlRef, 0>>(KdlRef{kc, n}, op, environment, period, substeps,
                                                   n);
  return std::make_unique<Rk4Stepper<VirtualModel, 0>>(VirtualModel(robot), op, environment, period,
                                                       substeps, n);
}

}  // namespace teleop::sim::detail
