#include "teleop/model/planar_chain.hpp"

#include <cmath>
#include <stdexcept>

#include "teleop/util/error.hpp"

namespace teleop::model {

PlanarChain::PlanarChain(const PlanarParams& p) : p_(p), n_(static_cast<int>(p.m.size())) {
  if (n_ < 1 || p.l.size() != n_ || p.I.size() != n_)
    throw InputError("planar needs m, l and I of one length n >= 1");
  links_.resize(static_cast<size_t>(n_));
  qd_ = Vector::Zero(n_);
}

std::unique_ptr<RobotModel> PlanarChain::clone() const { return std::make_unique<PlanarChain>(p_); }

void PlanarChain::update_raw(const double* q, const double* qd) noexcept {
  double theta = 0.0, w = 0.0;
  Vector2 o(0.0, 0.0);
  for (int i = 0; i < n_; ++i) {
    Link& k = links_[static_cast<size_t>(i)];
    theta += q[i];
    w += qd[i];
    k.trig.eval(theta, k.s, k.c);
    k.w = w;
    k.o = o;
    o += p_.l[i] * Vector2(k.s, k.c);
    k.e = o;
  }
  for (int i = 0; i < n_; ++i) qd_[i] = qd[i];
}

void PlanarChain::gravity_raw(double* g) const noexcept {
  // G_i = ∂U/∂q_i = −g Σ_{k≥i} m_k (x_k − o_i,x): turning joint i moves every point
  // beyond it by (y − o_y, −(x − o_x)) per radian.
  double mass = 0.0, mx = 0.0;
  for (int i = n_ - 1; i >= 0; --i) {
    const Link& k = links_[static_cast<size_t>(i)];
    mass += p_.m[i];
    mx += p_.m[i] * k.e[0];
    g[i] = -p_.gravity * (mx - mass * k.o[0]);
  }
}

Vector3 PlanarChain::ee_position() const noexcept {
  const Vector2& e = links_.back().e;
  return {e[0], e[1], 0.0};
}

Vector3 PlanarChain::ee_velocity() const noexcept {
  Vector2 v(0.0, 0.0);
  for (int i = 0; i < n_; ++i) {
    const Link& k = links_[static_cast<size_t>(i)];
    v += p_.l[i] * k.w * Vector2(k.c, -k.s);
  }
  return {v[0], v[1], 0.0};
}

void PlanarChain::jt_raw(double fx, double fy, double* tau) const noexcept {
  const Vector2 p = links_.back().e;
  for (int i = 0; i < n_; ++i) {
    const Vector2& o = links_[static_cast<size_t>(i)].o;
    tau[i] = (p[1] - o[1]) * fx - (p[0] - o[0]) * fy;
  }
}

namespace {
using V3 = std::array<double, 3>;
using M3 = std::array<double, 9>;

// Planar spatial algebra, motion m = (ω, v_x, v_y), force f = (n_z, f_x, f_y).
inline V3 cross_motion(const V3& v, const V3& m) {
  return {0.0, -v[0] * m[2] + v[2] * m[0], v[0] * m[1] - v[1] * m[0]};
}
inline V3 cross_force(const V3& v, const V3& f) {
  return {v[1] * f[2] - v[2] * f[1], -v[0] * f[2], v[0] * f[1]};
}
inline V3 mul(const M3& a, const V3& x) {
  return {a[0] * x[0] + a[1] * x[1] + a[2] * x[2], a[3] * x[0] + a[4] * x[1] + a[5] * x[2],
          a[6] * x[0] + a[7] * x[1] + a[8] * x[2]};
}
inline double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
}  // namespace

void PlanarChain::forward_dynamics_raw(const double* tau, double* qdd) noexcept {
  // Articulated body algorithm in base-frame coordinates (Featherstone, RBDA ch. 7).
  // Joint i turns about −z (positive q is clockwise) through o_i: S_i = (−1, −o_y, o_x).
  V3 v{0.0, 0.0, 0.0};
  for (int i = 0; i < n_; ++i) {
    Link& k = links_[static_cast<size_t>(i)];
    k.S = {-1.0, -k.o[1], k.o[0]};
    const V3 vj{k.S[0] * qd_[i], k.S[1] * qd_[i], k.S[2] * qd_[i]};
    v = {v[0] + vj[0], v[1] + vj[1], v[2] + vj[2]};
    k.cbias = cross_motion(v, vj);
    // Spatial inertia about the base origin: point mass m at e plus rotational inertia I.
    const double m = p_.m[i], ex = k.e[0], ey = k.e[1];
    k.IA = {p_.I[i] + m * (ex * ex + ey * ey), -m * ey, m * ex, -m * ey, m, 0.0, m * ex, 0.0, m};
    k.pA = cross_force(v, mul(k.IA, v));
  }
  for (int i = n_ - 1; i >= 0; --i) {
    Link& k = links_[static_cast<size_t>(i)];
    k.U = mul(k.IA, k.S);
    k.D = dot(k.S, k.U);
    k.u = tau[i] - dot(k.S, k.pA);
    if (i > 0) {
      Link& parent = links_[static_cast<size_t>(i - 1)];
      M3 ia = k.IA;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) ia[3 * r + c] -= k.U[r] * k.U[c] / k.D;
      const V3 iac = mul(ia, k.cbias);
      const double ud = k.u / k.D;
      for (int r = 0; r < 9; ++r) parent.IA[r] += ia[r];
      for (int r = 0; r < 3; ++r) parent.pA[r] += k.pA[r] + iac[r] + k.U[r] * ud;
    }
  }
  V3 a{0.0, 0.0, p_.gravity};  // gravity as an upward acceleration of the base
  for (int i = 0; i < n_; ++i) {
    const Link& k = links_[static_cast<size_t>(i)];
    const V3 ap{a[0] + k.cbias[0], a[1] + k.cbias[1], a[2] + k.cbias[2]};
    qdd[i] = (k.u - dot(k.U, ap)) / k.D;
    a = {ap[0] + k.S[0] * qdd[i], ap[1] + k.S[1] * qdd[i], ap[2] + k.S[2] * qdd[i]};
  }
}

void PlanarChain::positions(const Vector& q, std::vector<Vector2>& o,
                            std::vector<Vector2>& e) const {
  o.assign(static_cast<size_t>(n_), Vector2::Zero());
  e.assign(static_cast<size_t>(n_), Vector2::Zero());
  double theta = 0.0;
  Vector2 p(0.0, 0.0);
  for (int i = 0; i < n_; ++i) {
    theta += q[i];
    o[static_cast<size_t>(i)] = p;
    p += p_.l[i] * Vector2(std::sin(theta), std::cos(theta));
    e[static_cast<size_t>(i)] = p;
  }
}

Matrix PlanarChain::mass_matrix(const Vector& q) const {
  // M = Σ_k I_k Jω_kᵀ Jω_k + m_k J_kᵀ J_k, J_k the Jacobian of point mass k.
  std::vector<Vector2> o, e;
  positions(q, o, e);
  Matrix m = Matrix::Zero(n_, n_);
  for (int k = 0; k < n_; ++k) {
    Jacobian jk = Jacobian::Zero(2, n_);
    for (int i = 0; i <= k; ++i) {
      const Vector2 r = e[static_cast<size_t>(k)] - o[static_cast<size_t>(i)];
      jk.col(i) << r[1], -r[0];
    }
    m += p_.m[k] * jk.transpose() * jk;
    m.topLeftCorner(k + 1, k + 1).array() += p_.I[k];
  }
  return m;
}

Matrix PlanarChain::coriolis_matrix(const Vector& q, const Vector& qd) const {
  // C = Σ_k m_k J_kᵀ J̇_k; then Ṁ = C + Cᵀ, so Ṁ − 2C = Cᵀ − C is skew-symmetric,
  // and C q̇ is the Coriolis/centrifugal torque of the point masses (the rotational
  // inertias turn with constant Jacobians and contribute none).
  std::vector<Vector2> o, e;
  positions(q, o, e);
  std::vector<Vector2> vo(static_cast<size_t>(n_)), ve(static_cast<size_t>(n_));
  double theta = 0.0, w = 0.0;
  Vector2 v(0.0, 0.0);
  for (int i = 0; i < n_; ++i) {
    theta += q[i];
    w += qd[i];
    vo[static_cast<size_t>(i)] = v;
    v += p_.l[i] * w * Vector2(std::cos(theta), -std::sin(theta));
    ve[static_cast<size_t>(i)] = v;
  }
  Matrix c = Matrix::Zero(n_, n_);
  for (int k = 0; k < n_; ++k) {
    Jacobian jk = Jacobian::Zero(2, n_), jdk = Jacobian::Zero(2, n_);
    for (int i = 0; i <= k; ++i) {
      const Vector2 r = e[static_cast<size_t>(k)] - o[static_cast<size_t>(i)];
      const Vector2 rd = ve[static_cast<size_t>(k)] - vo[static_cast<size_t>(i)];
      jk.col(i) << r[1], -r[0];
      jdk.col(i) << rd[1], -rd[0];
    }
    c += p_.m[k] * jk.transpose() * jdk;
  }
  return c;
}

double PlanarChain::potential_energy(const Vector& q) const {
  std::vector<Vector2> o, e;
  positions(q, o, e);
  double u = 0.0;
  for (int k = 0; k < n_; ++k) u += p_.m[k] * p_.gravity * e[static_cast<size_t>(k)][1];
  return u;
}

}  // namespace teleop::model
