// The RK4 of docs/simulation.md §2 step 5 for the planar2 arm, on two SIMD lanes: the batch
// simulator integrates the leader and the follower in one pass (lane 0 and lane 1), an
// endpoint of the distributed runtime integrates its one plant in both lanes. Each lane
// carries the operator's impedance (zero without an operator) and the wall (zero without
// contact), so both plants run the same instructions.
//
// The equations are those of the generic stepper (plant_stepper.cpp with Planar2::*_raw
// and AngleTrig), regrouped so that the velocity enters last (see acceleration()); the
// results agree with it to round-off (tests/unit/sim/test_integrator.cpp). The operator's reference
// is evaluated once per control period on the stage-time grid (Reference::eval_grid).
// docs/results.md has the measurements.

#include <cmath>
#include <limits>
#include <vector>

#include "plant_stepper.hpp"
#include "teleop/model/planar2.hpp"
#include "teleop/model/trig.hpp"
#include "teleop/util/hot_clones.hpp"

namespace teleop::sim::detail {
namespace {

// GCC vector extensions: two doubles, SSE2 (the x86-64 baseline), no intrinsics needed.
typedef double v2 __attribute__((vector_size(16)));
typedef long long v2i __attribute__((vector_size(16)));

constexpr long long kAbsMask = 0x7fffffffffffffffLL;
constexpr double kInf = std::numeric_limits<double>::infinity();

inline v2 splat(double x) noexcept { return v2{x, x}; }

/// AngleTrig (model/trig.hpp) on two lanes, the same arithmetic lane by lane.
struct TrigLanes {
  v2 base{0.0, 0.0}, sb{0.0, 0.0}, cb{1.0, 1.0};

  void eval(v2 a, v2& s, v2& c) noexcept {
    v2 d = a - base;
    const v2 ad = (v2)((v2i)d & v2i{kAbsMask, kAbsMask});
    const v2i ok = ad <= model::AngleTrig::kMaxStep;  // false for NaN: libm propagates it
    if (__builtin_expect(!(ok[0] && ok[1]), 0)) {
      for (int l = 0; l < 2; ++l)
        if (!ok[l]) {
          base[l] = a[l];
          sb[l] = std::sin(a[l]);
          cb[l] = std::cos(a[l]);
        }
      d = a - base;  // 0 in a re-based lane: then s = sb and c = cb exactly
    }
    const v2 d2 = d * d;
    const v2 sd = d * (1.0 + d2 * (-1.0 / 6 + d2 * (1.0 / 120)));
    const v2 cd = 1.0 + d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720)));
    s = sb * cd + cb * sd;
    c = cb * cd - sb * sd;
  }
  /// Lane l in both lanes (a single plant's state).
  TrigLanes lane(int l) const noexcept {
    TrigLanes r;
    r.base = splat(base[l]), r.sb = splat(sb[l]), r.cb = splat(cb[l]);
    return r;
  }
  /// Lane 0 of a and lane 0 of b.
  static TrigLanes join(const TrigLanes& a, const TrigLanes& b) noexcept {
    TrigLanes r;
    r.base = v2{a.base[0], b.base[0]}, r.sb = v2{a.sb[0], b.sb[0]}, r.cb = v2{a.cb[0], b.cb[0]};
    return r;
  }
};

/// What one plant contributes to a lane.
struct LaneConstants {
  model::Planar2::Constants m;
  double kh = 0.0, bh = 0.0;                                  // operator impedance K_h, B_h
  double wk = 0.0, wb = 0.0, wpos = 0.0, nx = 1.0, ny = 0.0;  // wall K, B, position, normal
  double lim0 = kInf, lim1 = kInf;                            // the joints' torque limits
};

/// Two lanes' constants and this period's held torque and local gains.
struct Lanes {
  v2 a, b, c, det0, b2, l1, l2, kh, bh, wk, wb, wpos, nx, ny;
  v2 g1, g2, lim0, lim1;  // gravity (it cancels but for the torque limits) and the limits
  v2 held0, held1, kv, kp;
};

/// The motors' torque held − k_v q̇ − k_p q + G of both joints, clipped to ±lim (docs/models.md
/// §7): the change clipping makes to τ (0 in a lane where it does not act), added to rr0, rr1
/// of acceleration(); `clipped` marks a lane where it acted. Rarely taken: out of line.
__attribute__((noinline)) void clip_lanes(const Lanes& P, v2 m0, v2 m1, v2& rr0, v2& rr1,
                                          v2i& clipped) noexcept {
  for (int l = 0; l < 2; ++l) {
    double tau[2] = {m0[l], m1[l]};
    const double limit[2] = {P.lim0[l], P.lim1[l]};
    if (clip_torque(tau, limit, 2)) {
      rr0[l] += tau[0] - m0[l];
      rr1[l] += tau[1] - m1[l];
      clipped[l] = -1;
    }
  }
}

/// q̈ of both lanes at a stage state; r0, r1 = the operator's reference at the stage time.
///
/// M q̈ = τ − C q̇ − G with τ = held − k_v q̇ − k_p q + G + τ_h − J_fᵀ n F_e. The
/// controller's gravity compensation and the plant's gravity are the same function and
/// cancel, so neither is evaluated. Everything that depends on the stage position only
/// (trig, M⁻¹, the Jacobian, contact or not) is computed first; the velocity enters last
/// through terms linear in q̇ and the Coriolis term, so the chain from one stage's q̈ to the
/// next stage's is a few multiply-adds long (the RK4 is latency-bound: docs/results.md).
inline void acceleration(const Lanes& P, TrigLanes& t1, TrigLanes& t12, v2 q1, v2 q2, v2 w1, v2 w2,
                         v2 r0, v2 r1, v2& a1, v2& a2, v2i& clipped) noexcept {
  v2 s1, c1, s12, c12;
  t1.eval(q1, s1, c1);
  t12.eval(q1 + q2, s12, c12);
  const v2 s2 = s12 * c1 - c12 * s1;  // q2 = (q1 + q2) − q1
  const v2 c2 = c12 * c1 + s12 * s1;
  // M⁻¹ (docs/models.md §2); det M = a c − c² − b² c2².
  const v2 inv_det = 1.0 / (P.det0 - P.b2 * (c2 * c2));
  const v2 i11 = P.c * inv_det, i12 = -(P.c + P.b * c2) * inv_det,
           i22 = (P.a + 2.0 * P.b * c2) * inv_det;
  // Wall: p = n·x − position; ṗ = n·(J q̇) = u·q̇ with u = Jᵀ n, J = [x1  l2 c12; −x0  −l2 s12].
  const v2 x0 = P.l1 * s1 + P.l2 * s12, x1 = P.l1 * c1 + P.l2 * c12;
  const v2 u0 = x1 * P.nx - x0 * P.ny, u1 = P.l2 * (c12 * P.nx - s12 * P.ny);
  const v2 p = P.nx * x0 + P.ny * x1 - P.wpos;
  const v2i contact = p >= 0.0;  // F_e = K p + B ṗ in contact, else 0
  const v2 kw = (v2)((v2i)P.wk & contact), bw = (v2)((v2i)P.wb & contact);
  // Position-only part of τ − G: held − k_p q + K_h (q_ref − q) − u K p.
  const v2 kwp = kw * p;
  const v2 b0 = P.held0 - P.kp * q1 + P.kh * (r0 - q1) - u0 * kwp;
  const v2 b1 = P.held1 - P.kp * q2 + P.kh * (r1 - q2) - u1 * kwp;
  // Velocity part: −(k_v + B_h) q̇ − u B (u·q̇), and −C q̇ = b s2 [2 q̇1 q̇2 + q̇2², −q̇1²].
  const v2 damp = P.kv + P.bh, bs = P.b * s2;
  const v2 bu0 = bw * u0, bu1 = bw * u1;
  const v2 L00 = -damp - bu0 * u0, L01 = -(bu0 * u1), L11 = -damp - bu1 * u1;
  v2 rr0 = b0 + (L00 * w1 + L01 * w2) + bs * (w2 * (2.0 * w1 + w2));
  v2 rr1 = b1 + (L01 * w1 + L11 * w2) - bs * (w1 * w1);
  // The motors' torque against the limits: off the chain to q̈ unless a limit acts.
  const v2 m0 = P.held0 - P.kv * w1 - P.kp * q1 - P.g1 * s1 - P.g2 * s12;
  const v2 m1 = P.held1 - P.kv * w2 - P.kp * q2 - P.g2 * s12;
  const v2i abs_mask{kAbsMask, kAbsMask};
  const v2i over = ((v2)((v2i)m0 & abs_mask) > P.lim0) | ((v2)((v2i)m1 & abs_mask) > P.lim1);
  if (__builtin_expect(over[0] | over[1], 0)) clip_lanes(P, m0, m1, rr0, rr1, clipped);
  a1 = i11 * rr0 + i12 * rr1;
  a2 = i12 * rr0 + i22 * rr1;
}

class Planar2Rk4 final : public PlantStepper {
 public:
  Planar2Rk4(const LaneConstants& k, env::ImpedanceOperator* op, double period, int substeps)
      : k_(k),
        op_(op),
        h_(period),
        substeps_(substeps),
        grid_(op ? static_cast<size_t>(2 * substeps + 1) * 2 : 0, 0.0) {}

  void integrate(double t, const double* held, double kv, double kp, double* q,
                 double* qd) noexcept override {
    const Inputs in{held, kv, kp, q, qd};
    // Both lanes carry this plant; lane 1's results are discarded.
    TrigLanes t1 = t1_, t12 = t12_;
    run(*this, *this, t, in, in, t1, t12, /*store_b=*/false);
    t1_ = t1.lane(0);
    t12_ = t12.lane(0);
  }

  bool integrate_pair(PlantStepper& other, double t, const Inputs& a,
                      const Inputs& b) noexcept override {
    auto* o = dynamic_cast<Planar2Rk4*>(&other);
    if (!o || o->substeps_ != substeps_ || o->h_ != h_) return false;
    // Lane 0 carries this plant, lane 1 the other.
    TrigLanes t1 = TrigLanes::join(t1_, o->t1_), t12 = TrigLanes::join(t12_, o->t12_);
    run(*this, *o, t, a, b, t1, t12, /*store_b=*/true);
    t1_ = t1.lane(0), t12_ = t12.lane(0);
    o->t1_ = t1.lane(1), o->t12_ = t12.lane(1);
    return true;
  }

 private:
  /// The operator's reference on the stage-time grid t + j·dt/2, j = 0 … 2·substeps.
  const double* reference_grid(double t) noexcept {
    if (!op_) return nullptr;
    op_->reference().eval_grid(t, 0.5 * (h_ / substeps_), 2 * substeps_ + 1, grid_.data());
    return grid_.data();
  }

  // Compiled twice, for the x86-64 baseline (SSE2) and for x86-64-v3 (AVX2, FMA, and
  // three-operand instructions: a third fewer instructions here), chosen when the program
  // loads (GCC function multi-versioning). With FMA the results differ in the last bits.
  TELEOP_HOT_CLONES
  static void run(Planar2Rk4& A, Planar2Rk4& B, double t, const Inputs& ia, const Inputs& ib,
                  TrigLanes& t1, TrigLanes& t12, bool store_b) noexcept {
    const LaneConstants &ka = A.k_, &kb = B.k_;
    const Lanes P{
        {ka.m.a, kb.m.a},   {ka.m.b, kb.m.b},   {ka.m.c, kb.m.c},         {ka.m.det0, kb.m.det0},
        {ka.m.b2, kb.m.b2}, {ka.m.l1, kb.m.l1}, {ka.m.l2, kb.m.l2},       {ka.kh, kb.kh},
        {ka.bh, kb.bh},     {ka.wk, kb.wk},     {ka.wb, kb.wb},           {ka.wpos, kb.wpos},
        {ka.nx, kb.nx},     {ka.ny, kb.ny},     {ka.m.g1, kb.m.g1},       {ka.m.g2, kb.m.g2},
        {ka.lim0, kb.lim0}, {ka.lim1, kb.lim1}, {ia.held[0], ib.held[0]}, {ia.held[1], ib.held[1]},
        {ia.kv, ib.kv},     {ia.kp, ib.kp}};
    const double* ga = A.reference_grid(t);
    const double* gb = &A == &B ? ga : B.reference_grid(t);
    auto ref = [&](int j, v2& r0, v2& r1) {
      r0 = v2{ga ? ga[2 * j] : 0.0, gb ? gb[2 * j] : 0.0};
      r1 = v2{ga ? ga[2 * j + 1] : 0.0, gb ? gb[2 * j + 1] : 0.0};
    };
    v2 q1{ia.q[0], ib.q[0]}, q2{ia.q[1], ib.q[1]};
    v2 w1{ia.qd[0], ib.qd[0]}, w2{ia.qd[1], ib.qd[1]};
    v2i clipped{0, 0};  // a lane whose torque limits acted at a stage
    const double dt = A.h_ / A.substeps_;
    const double half = 0.5 * dt, w = dt / 6.0;
    for (int s = 0; s < A.substeps_; ++s) {
      // The sums k1 + 2 k2 + 2 k3 + k4 are accumulated as the stages come (the same order
      // of additions), so that fewer values stay live across the four stages.
      v2 r0, r1, a1, a2;
      // k1 at (q, q̇), t_s
      ref(2 * s, r0, r1);
      acceleration(P, t1, t12, q1, q2, w1, w2, r0, r1, a1, a2, clipped);
      v2 sq1 = w1, sq2 = w2, sw1 = a1, sw2 = a2;
      // k2 at t_s + dt/2
      ref(2 * s + 1, r0, r1);
      v2 v1 = w1 + half * a1, v2_ = w2 + half * a2;
      acceleration(P, t1, t12, q1 + half * sq1, q2 + half * sq2, v1, v2_, r0, r1, a1, a2, clipped);
      sq1 += 2.0 * v1, sq2 += 2.0 * v2_, sw1 += 2.0 * a1, sw2 += 2.0 * a2;
      // k3 at t_s + dt/2
      const v2 p1 = q1 + half * v1, p2 = q2 + half * v2_;
      v1 = w1 + half * a1, v2_ = w2 + half * a2;
      acceleration(P, t1, t12, p1, p2, v1, v2_, r0, r1, a1, a2, clipped);
      sq1 += 2.0 * v1, sq2 += 2.0 * v2_, sw1 += 2.0 * a1, sw2 += 2.0 * a2;
      // k4 at t_s + dt
      ref(2 * s + 2, r0, r1);
      const v2 e1 = q1 + dt * v1, e2 = q2 + dt * v2_;
      v1 = w1 + dt * a1, v2_ = w2 + dt * a2;
      acceleration(P, t1, t12, e1, e2, v1, v2_, r0, r1, a1, a2, clipped);
      sq1 += v1, sq2 += v2_, sw1 += a1, sw2 += a2;
      q1 += w * sq1;
      q2 += w * sq2;
      w1 += w * sw1;
      w2 += w * sw2;
    }
    ia.q[0] = q1[0], ia.q[1] = q2[0], ia.qd[0] = w1[0], ia.qd[1] = w2[0];
    if (store_b) ib.q[0] = q1[1], ib.q[1] = q2[1], ib.qd[0] = w1[1], ib.qd[1] = w2[1];
    if (clipped[0]) A.saturated_ = true;
    if (store_b && clipped[1]) B.saturated_ = true;
  }

  LaneConstants k_;
  env::ImpedanceOperator* op_;
  double h_;
  int substeps_;
  std::vector<double> grid_;  // (2·substeps + 1) × 2 reference values, sized once
  TrigLanes t1_, t12_;        // sin/cos bases of q1 and q1 + q2 (both lanes equal)
};

}  // namespace

std::unique_ptr<PlantStepper> make_planar2_stepper(model::Planar2& robot,
                                                   env::ImpedanceOperator* op,
                                                   const env::Environment* environment,
                                                   double period, int substeps,
                                                   const model::Vector& torque_limit) {
  LaneConstants k;
  k.m = robot.constants();
  if (torque_limit.size() == 2) k.lim0 = torque_limit[0], k.lim1 = torque_limit[1];
  if (op) {
    if (op->reference().dof() != 2) return nullptr;
    k.kh = op->params().K;
    k.bh = op->params().B;
  } else if (const auto* wall = dynamic_cast<const env::Wall*>(environment)) {
    const env::WallParams& p = wall->params();
    k.wk = p.K, k.wb = p.B, k.wpos = p.position;
    const model::Vector3 n = wall->direction();
    if (n[2] != 0.0) return nullptr;  // not in the arm's plane: the generic stepper
    k.nx = n[0], k.ny = n[1];
  } else if (!dynamic_cast<const env::FreeSpace*>(environment)) {
    return nullptr;  // another environment: the generic stepper calls it
  }
  return std::make_unique<Planar2Rk4>(k, op, period, substeps);
}

}  // namespace teleop::sim::detail
