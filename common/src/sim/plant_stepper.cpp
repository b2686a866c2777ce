#include "plant_stepper.hpp"

#include <Eigen/Core>
#include <cmath>
#include <limits>

#include "teleop/model/kdl_chain.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/model/planar_chain.hpp"

namespace teleop::sim::detail {
namespace {

constexpr double kUnlimited = std::numeric_limits<double>::infinity();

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
  /// The motors' torque τ (gravity_raw is the model's G) clipped to ±limit.
  bool saturate(double* tau, const double* limit) noexcept {
    return clip_torque(tau, limit, static_cast<int>(v_.size()));
  }
  /// The motors' torque as forward_dynamics_raw takes it: unchanged (it includes G).
  void motor_to_dynamics_raw(double*) noexcept {}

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
             double period, int substeps, int n, const model::Vector& torque_limit,
             bool effort_input)
      : effort_input_(effort_input),
        m_(std::move(model)),
        op_(op),
        env_(environment),
        h_(period),
        substeps_(substeps),
        k_(n),
        g_(n),
        tau_(n),
        qs_(n),
        vs_(n),
        limit_(n),
        kq_{Joints<N>(n), Joints<N>(n), Joints<N>(n), Joints<N>(n)},
        kv_{Joints<N>(n), Joints<N>(n), Joints<N>(n), Joints<N>(n)} {
    for (int i = 0; i < n; ++i) {
      limit_.data()[i] = torque_limit.size() == n ? torque_limit[i] : kUnlimited;
      limited_ = limited_ || limit_.data()[i] < kUnlimited;
    }
  }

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
    if (effort_input_) {
      for (int i = 0; i < n; ++i) tau[i] = held[i];  // the device's effort, clipped already
      m_.motor_to_dynamics_raw(tau);
    } else {
      for (int i = 0; i < n; ++i) tau[i] = held[i] - kv * qd[i] - kp * q[i] + g[i];
      if (limited_ && m_.saturate(tau, limit_.data())) saturated_ = true;
    }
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

  bool effort_input_;  // a device's plant: held is the motors' whole torque
  Model m_;
  env::ImpedanceOperator* op_;
  const env::Environment* env_;
  double h_;
  int substeps_;
  Joints<N> k_, g_, tau_, qs_, vs_;
  Joints<N> limit_;       // the joints' torque limits (N·m)
  bool limited_ = false;  // one of them is finite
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
  bool saturate(double* tau, const double* limit) noexcept {
    return clip_torque(tau, limit, m->dof());
  }
  void motor_to_dynamics_raw(double*) noexcept {}
};

/// A KdlChain without the terms a stage does not need (docs/models.md §8, "Cost"). The
/// torque a stage builds always carries the exact gravity compensation +G(q) (the class
/// comment of PlantStepper), and the plant subtracts the same G(q): the two cancel, so
/// gravity_raw gives 0 and the forward dynamics leaves G out, q̈ = M⁻¹(τ − G − C q̇ − D q̇)
/// with two Newton–Euler passes fewer. Jᵀ F is computed only when F ≠ 0 (in contact), and
/// the tool's kinematics only when asked for (the follower's contact force).
///
/// The motors' torque is then τ_c + G(q), τ_c the stage's torque without gravity. Clipped
/// to ±limit it is clip(τ_c + G) − G in the same terms, which needs G: it is evaluated only
/// when some |τ_c,i| exceeds margin_i = limit_i − max_q |G_i(q)| (KdlChain::gravity_bound),
/// below which no joint can reach its limit.
struct KdlRef {
  KdlRef(model::KdlChain* chain, const model::Vector& torque_limit)
      : m(chain),
        n(chain->dof()),
        margin(static_cast<size_t>(n), kUnlimited),
        g(static_cast<size_t>(n), 0.0) {
    if (torque_limit.size() != n) return;
    const model::Vector bound = chain->gravity_bound();
    for (int i = 0; i < n; ++i)
      if (torque_limit[i] < kUnlimited) margin[static_cast<size_t>(i)] = torque_limit[i] - bound[i];
  }
  model::KdlChain* m;
  int n;
  std::vector<double> margin, g;  // N·m; g: G(q) when it is needed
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
  bool saturate(double* tau_c, const double* limit) noexcept {
    bool near = false;
    for (int i = 0; i < n; ++i) near = near || std::abs(tau_c[i]) > margin[static_cast<size_t>(i)];
    if (!near) return false;
    double* gq = g.data();
    m->gravity_raw(gq);
    bool clipped = false;
    for (int i = 0; i < n; ++i) {
      const double motor = tau_c[i] + gq[i];
      if (motor > limit[i]) {
        tau_c[i] = limit[i] - gq[i];
        clipped = true;
      } else if (motor < -limit[i]) {
        tau_c[i] = -limit[i] - gq[i];
        clipped = true;
      }
    }
    return clipped;
  }
  /// The motors' torque τ as forward_dynamics_raw takes it (without gravity): τ − G(q).
  void motor_to_dynamics_raw(double* tau) noexcept {
    double* gq = g.data();
    m->gravity_raw(gq);
    for (int i = 0; i < n; ++i) tau[i] -= gq[i];
  }
};

}  // namespace

std::unique_ptr<PlantStepper> make_plant_stepper(model::RobotModel& robot,
                                                 env::ImpedanceOperator* op,
                                                 const env::Environment* environment, double period,
                                                 int substeps, const model::Vector& torque_limit,
                                                 bool effort_input) {
  const int n = robot.dof();
  const model::Vector& lim = torque_limit;
  const bool e = effort_input;
  if (auto* p2 = dynamic_cast<model::Planar2*>(&robot)) {
    if (!e)
      if (auto fast = make_planar2_stepper(*p2, op, environment, period, substeps, lim))
        return fast;
    return std::make_unique<Rk4Stepper<Ref<model::Planar2>, 2>>(
        Ref<model::Planar2>{p2}, op, environment, period, substeps, n, lim, e);
  }
  if (auto* pc = dynamic_cast<model::PlanarChain*>(&robot))
    return std::make_unique<Rk4Stepper<Ref<model::PlanarChain>, 0>>(
        Ref<model::PlanarChain>{pc}, op, environment, period, substeps, n, lim, e);
  if (auto* kc = dynamic_cast<model::KdlChain*>(&robot))
    return std::make_unique<Rk4Stepper<KdlRef, 0>>(KdlRef(kc, lim), op, environment, period,
                                                   substeps, n, lim, e);
  return std::make_unique<Rk4Stepper<VirtualModel, 0>>(VirtualModel(robot), op, environment, period,
                                                       substeps, n, lim, e);
}

}  // namespace teleop::sim::detail
