#include "teleop/model/kdl_chain.hpp"

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainfksolvervel_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>
#include <limits>
#include <sstream>

#include "teleop/model/urdf_check.hpp"
#include "teleop/util/error.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::model {
namespace {

std::string quoted(const std::string& kind, const std::string& name) {
  return kind + " \"" + name + "\"";
}

/// The joints of the chain, base to tool, each of a type KDL models. The document passed
/// check_urdf_document (urdf_check.hpp): the links exist, the tool descends from the base
/// and the chain's inertials are physical.
std::vector<urdf::JointConstSharedPtr> check_chain(const urdf::ModelInterface& m,
                                                   const UrdfParams& p) {
  std::vector<urdf::JointConstSharedPtr> joints;
  urdf::LinkConstSharedPtr link = m.getLink(p.tool_link);
  while (link && link->name != p.base_link) {
    const urdf::JointConstSharedPtr j = link->parent_joint;
    if (!j) break;
    switch (j->type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC:
      case urdf::Joint::FIXED:
        break;
      default:
        throw UrdfError(quoted("joint", j->name),
                        "type not supported (revolute, continuous, prismatic or fixed)");
    }
    joints.insert(joints.begin(), j);
    link = m.getLink(j->parent_link_name);
  }
  if (!link || link->name != p.base_link)
    throw UrdfError(quoted("link", p.tool_link), "no chain from link \"" + p.base_link +
                                                     "\" to it (the tool link must "
                                                     "descend from the base link)");
  return joints;
}

/// The moving joints' <limit effort> (base to tool): the actuators' torque limits
/// (docs/models.md §7); +inf for a joint without <limit>. An effort that is not a finite
/// number > 0 cannot bound a torque: the joint is named.
Vector read_effort_limits(const std::vector<urdf::JointConstSharedPtr>& joints) {
  std::vector<double> effort;
  for (const urdf::JointConstSharedPtr& j : joints) {
    if (j->type == urdf::Joint::FIXED) continue;
    if (!j->limits) {
      effort.push_back(std::numeric_limits<double>::infinity());
      continue;
    }
    const double e = j->limits->effort;
    if (!(e > 0.0) || !std::isfinite(e)) {
      std::ostringstream s;
      s << "<limit effort> must be a finite number > 0 (the actuator's torque limit), got " << e;
      throw UrdfError(quoted("joint", j->name), s.str());
    }
    effort.push_back(e);
  }
  return Eigen::Map<const Vector>(effort.data(), static_cast<Eigen::Index>(effort.size()));
}

}  // namespace

/// Every solver and buffer of one instance. KDL's solvers keep a reference to the chain:
/// the chain is the first member and the Impl never moves (held by unique_ptr).
struct KdlChain::Impl {
  KDL::Chain chain;
  KDL::ChainFkSolverVel_recursive fk;
  KDL::ChainDynParam dyn;           // M(q); G(q) by a Newton–Euler pass with gravity
  KDL::ChainIdSolver_RNE rne_bias;  // zero gravity: C q̇ (and the joints' rotor inertia · 0)
  unsigned n;
  KDL::JntArrayVel state;  // q, q̇ of update()
  KDL::JntArray zero, out;
  KDL::Wrenches no_wrench;
  KDL::JntArray grav_out;
  KDL::JntSpaceInertiaMatrix mass;
  KDL::FrameVel tool;
  // The joints' axes and origins in the base frame and the tool point at the updated q:
  // Jᵀ f by z_i · ((p − o_i) × f) (revolute) or z_i · f (prismatic), an O(n) recursion of
  // our own (KDL 1.5's ChainJntToJacSolver allocates on every call).
  std::vector<KDL::Vector> axis, origin;
  std::vector<char> prismatic;
  KDL::Vector tool_point;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd rhs;
  bool fk_valid = false, jac_valid = false;

  Impl(const KDL::Chain& c, const KDL::Vector& g)
      : chain(c),
        fk(chain),
        dyn(chain, g),
        rne_bias(chain, KDL::Vector::Zero()),
        n(chain.getNrOfJoints()),
        state(n),
        zero(n),
        out(n),
        no_wrench(chain.getNrOfSegments(), KDL::Wrench::Zero()),
        grav_out(n),
        mass(n),
        axis(n),
        origin(n),
        prismatic(n, 0),
        llt(static_cast<Eigen::Index>(n)),
        rhs(static_cast<Eigen::Index>(n)) {}

  void ensure_fk() {
    if (fk_valid) return;
    fk.JntToCart(state, tool);
    fk_valid = true;
  }
  void ensure_jac() {
    if (jac_valid) return;
    KDL::Frame t = KDL::Frame::Identity();
    unsigned j = 0;
    for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
      const KDL::Segment& seg = chain.getSegment(s);
      const KDL::Joint& joint = seg.getJoint();
      double qs = 0.0;
      if (joint.getType() != KDL::Joint::None) {
        axis[j] = t.M * joint.JointAxis();
        origin[j] = t * joint.JointOrigin();
        const KDL::Joint::JointType k = joint.getType();
        prismatic[j] = k == KDL::Joint::TransAxis || k == KDL::Joint::TransX ||
                       k == KDL::Joint::TransY || k == KDL::Joint::TransZ;
        qs = state.q(j);
        ++j;
      }
      t = t * seg.pose(qs);
    }
    tool_point = t.p;
    jac_valid = true;
  }
  /// q̈ = M⁻¹ (rhs) with rhs already holding the generalized force.
  void solve(double* qdd) {
    dyn.JntToMass(state.q, mass);
    llt.compute(mass.data);
    llt.solveInPlace(rhs);
    for (unsigned i = 0; i < n; ++i) qdd[i] = rhs[i];
  }
};

KdlChain::KdlChain(const UrdfParams& p) : p_(p) {
  const std::string text = [&] {
    try {
      return util::read_regular_file(p.file, "URDF file", kMaxUrdfBytes);
    } catch (const std::runtime_error& e) {
      throw UrdfError(quoted("file", p.file), e.what());
    }
  }();
  check_urdf_document(text, p);  // before urdfdom and kdl_parser: a tree, physical masses
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text);
  if (!model)
    throw UrdfError(quoted("file", p.file),
                    "not a valid URDF document (the URDF parser's messages are above)");
  const std::vector<urdf::JointConstSharedPtr> joints = check_chain(*model, p);
  KDL::Tree tree;
  if (!kdl_parser::treeFromUrdfModel(*model, tree))
    throw UrdfError(quoted("file", p.file), "KDL could not build a tree from the URDF");
  KDL::Chain chain;
  if (!tree.getChain(p.base_link, p.tool_link, chain))
    throw UrdfError(quoted("link", p.tool_link),
                    "no chain from link \"" + p.base_link + "\" to it in the KDL tree");
  n_ = static_cast<int>(chain.getNrOfJoints());
  if (n_ < 1)
    throw UrdfError(quoted("link", p.tool_link),
                    "the chain from link \"" + p.base_link + "\" has no moving joint");
  Vector urdf_damping = Vector::Zero(n_);
  int k = 0;
  for (const urdf::JointConstSharedPtr& j : joints) {
    if (j->type == urdf::Joint::FIXED) continue;
    joint_names_.push_back(j->name);
    if (j->dynamics) urdf_damping[k] = j->dynamics->damping;
    ++k;
  }
  if (p.damping.size() == 0) {
    damping_ = urdf_damping;
  } else if (p.damping.size() != n_) {
    throw InputError("damping: expected " + std::to_string(n_) + " values, got " +
                     std::to_string(p.damping.size()));
  } else {
    damping_ = p.damping;
  }
  effort_ = read_effort_limits(joints);
  for (int i = 0; i < n_; ++i)
    if (!(damping_[i] >= 0.0) || !std::isfinite(damping_[i]))
      throw UrdfError(quoted("joint", joint_names_[static_cast<size_t>(i)]),
                      "damping must be a finite number >= 0");
  impl_ = std::make_unique<Impl>(chain, KDL::Vector(p.gravity[0], p.gravity[1], p.gravity[2]));
}

KdlChain::~KdlChain() = default;

KdlChain::KdlChain(const KdlChain& o)
    : p_(o.p_),
      impl_(std::make_unique<Impl>(o.impl_->chain,
                                   KDL::Vector(o.p_.gravity[0], o.p_.gravity[1], o.p_.gravity[2]))),
      n_(o.n_),
      damping_(o.damping_),
      effort_(o.effort_),
      joint_names_(o.joint_names_) {}

std::unique_ptr<RobotModel> KdlChain::clone() const {
  return std::unique_ptr<RobotModel>(new KdlChain(*this));
}

void KdlChain::update_raw(const double* q, const double* qd) noexcept {
  Impl& m = *impl_;
  for (int i = 0; i < n_; ++i) {
    m.state.q(static_cast<unsigned>(i)) = q[i];
    m.state.qdot(static_cast<unsigned>(i)) = qd[i];
  }
  m.fk_valid = m.jac_valid = false;
}

void KdlChain::gravity_raw(double* g) const noexcept {
  // G(q): the Newton–Euler torque with q̇ = q̈ = 0, the torque that holds the arm.
  impl_->dyn.JntToGravity(impl_->state.q, impl_->grav_out);
  for (int i = 0; i < n_; ++i) g[i] = impl_->grav_out(static_cast<unsigned>(i));
}

Vector3 KdlChain::ee_position() const noexcept {
  impl_->ensure_fk();
  const KDL::Vector& x = impl_->tool.p.p;
  return {x.x(), x.y(), x.z()};
}

Vector3 KdlChain::ee_velocity() const noexcept {
  impl_->ensure_fk();
  const KDL::Vector& v = impl_->tool.p.v;
  return {v.x(), v.y(), v.z()};
}

void KdlChain::jt_raw(double fx, double fy, double fz, double* tau) const noexcept {
  Impl& m = *impl_;
  m.ensure_jac();
  const KDL::Vector f(fx, fy, fz);
  for (int i = 0; i < n_; ++i) {
    const size_t k = static_cast<size_t>(i);
    tau[i] = m.prismatic[k] ? KDL::dot(m.axis[k], f)
                            : KDL::dot(m.axis[k], (m.tool_point - m.origin[k]) * f);
  }
}

void KdlChain::forward_dynamics_without_gravity_raw(const double* tau_c, double* qdd) noexcept {
  Impl& m = *impl_;
  m.rne_bias.CartToJnt(m.state.q, m.state.qdot, m.zero, m.no_wrench, m.out);  // C q̇
  for (int i = 0; i < n_; ++i) {
    const unsigned u = static_cast<unsigned>(i);
    m.rhs[i] = tau_c[i] - m.out(u) - damping_[i] * m.state.qdot(u);
  }
  m.solve(qdd);
}

void KdlChain::forward_dynamics_raw(const double* tau, double* qdd) noexcept {
  Impl& m = *impl_;
  m.dyn.JntToGravity(m.state.q, m.grav_out);                                  // G
  m.rne_bias.CartToJnt(m.state.q, m.state.qdot, m.zero, m.no_wrench, m.out);  // C q̇
  for (int i = 0; i < n_; ++i) {
    const unsigned u = static_cast<unsigned>(i);
    m.rhs[i] = tau[i] - m.grav_out(u) - m.out(u) - damping_[i] * m.state.qdot(u);
  }
  m.solve(qdd);
}

Vector KdlChain::gravity_bound() const {
  // Joint i's axis passes through its origin o_i; a joint's motion is a rotation about a line
  // through its origin (it leaves the distances within a segment unchanged), so the distance
  // from o_i to body j's centre of mass is at most |tip of i's segment − o_i| + the length
  // bound of each later segment (|o_s| + |f_tip − o_s|) + |c_j| (c_j in j's tip frame).
  const KDL::Chain& ch = impl_->chain;
  auto prismatic = [](const KDL::Joint& j) {
    return j.getType() >= KDL::Joint::TransAxis && j.getType() <= KDL::Joint::TransZ;
  };
  const double g = p_.gravity.norm();
  const unsigned ns = ch.getNrOfSegments();
  Vector bound = Vector::Zero(n_);
  int i = -1;
  for (unsigned si = 0; si < ns; ++si) {
    const KDL::Joint& ji = ch.getSegment(si).getJoint();
    if (ji.getType() == KDL::Joint::None) continue;
    ++i;
    const bool prismatic_i = prismatic(ji);
    double reach = (ch.getSegment(si).getFrameToTip().p - ji.JointOrigin()).Norm();
    for (unsigned sj = si; sj < ns && std::isfinite(bound[i]); ++sj) {
      const KDL::Segment& seg = ch.getSegment(sj);
      const KDL::Joint& jj = seg.getJoint();
      if (sj > si) {
        if (prismatic(jj))
          reach = std::numeric_limits<double>::infinity();
        else
          reach += jj.JointOrigin().Norm() + (seg.getFrameToTip().p - jj.JointOrigin()).Norm();
      }
      const double m = seg.getInertia().getMass();
      if (m == 0.0) continue;
      bound[i] += g * m * (prismatic_i ? 1.0 : reach + seg.getInertia().getCOG().Norm());
    }
  }
  return bound;
}

Matrix KdlChain::mass_matrix(const Vector& q) const {
  KDL::ChainDynParam dyn(impl_->chain, KDL::Vector::Zero());
  KDL::JntArray jq(static_cast<unsigned>(n_));
  jq.data = q;
  KDL::JntSpaceInertiaMatrix h(static_cast<unsigned>(n_));
  dyn.JntToMass(jq, h);
  return h.data;
}

Vector KdlChain::coriolis_vector(const Vector& q, const Vector& qd) const {
  KDL::ChainDynParam dyn(impl_->chain, KDL::Vector::Zero());
  KDL::JntArray jq(static_cast<unsigned>(n_)), jqd(static_cast<unsigned>(n_)),
      c(static_cast<unsigned>(n_));
  jq.data = q;
  jqd.data = qd;
  dyn.JntToCoriolis(jq, jqd, c);
  return c.data;
}

Matrix KdlChain::coriolis_matrix(const Vector& q, const Vector& qd) const {
  Matrix c(n_, n_);
  for (int j = 0; j < n_; ++j) {
    const Vector e = Vector::Unit(n_, j);
    c.col(j) = 0.25 * (coriolis_vector(q, e + qd) - coriolis_vector(q, e - qd));
  }
  return c;
}

double KdlChain::potential_energy(const Vector& q) const {
  // U = −Σ m_i g·c_i, c_i the centre of mass of segment i in the base frame.
  const KDL::Chain& ch = impl_->chain;
  KDL::ChainFkSolverPos_recursive fk(ch);
  KDL::JntArray jq(static_cast<unsigned>(n_));
  jq.data = q;
  const KDL::Vector g(p_.gravity[0], p_.gravity[1], p_.gravity[2]);
  double u = 0.0;
  for (unsigned s = 0; s < ch.getNrOfSegments(); ++s) {
    const KDL::RigidBodyInertia& in = ch.getSegment(s).getInertia();
    if (in.getMass() == 0.0) continue;
    KDL::Frame f;
    fk.JntToCart(jq, f, static_cast<int>(s) + 1);
    u -= in.getMass() * KDL::dot(g, f * in.getCOG());
  }
  return u;
}

Eigen::Matrix<double, 6, Eigen::Dynamic> KdlChain::jacobian6(const Vector& q) const {
  KDL::ChainJntToJacSolver solver(impl_->chain);
  KDL::JntArray jq(static_cast<unsigned>(n_));
  jq.data = q;
  KDL::Jacobian j(static_cast<unsigned>(n_));
  solver.JntToJac(jq, j);
  return j.data;
}

void KdlChain::tool_pose(const Vector& q, Vector3& position, Eigen::Matrix3d& rotation) const {
  KDL::ChainFkSolverPos_recursive fk(impl_->chain);
  KDL::JntArray jq(static_cast<unsigned>(n_));
  jq.data = q;
  KDL::Frame f;
  fk.JntToCart(jq, f);
  position = Vector3(f.p.x(), f.p.y(), f.p.z());
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) rotation(r, c) = f.M(r, c);
}

double KdlChain::inverse_kinematics(const Vector3& position, const Eigen::Matrix3d& rotation,
                                    const Vector& seed, Vector& q, double* angle_error) const {
  Eigen::Matrix<double, 6, 1> weights;
  weights << 1.0, 1.0, 1.0, 0.1, 0.1, 0.1;
  KDL::ChainIkSolverPos_LMA ik(impl_->chain, weights, 1e-12, 1000);
  KDL::JntArray init(static_cast<unsigned>(n_)), out(static_cast<unsigned>(n_));
  init.data = seed;
  KDL::Rotation r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = rotation(i, j);
  const KDL::Frame goal(r, KDL::Vector(position[0], position[1], position[2]));
  ik.CartToJnt(init, goal, out);
  q = out.data;
  Vector3 x;
  Eigen::Matrix3d rr;
  tool_pose(q, x, rr);
  if (angle_error) *angle_error = Eigen::AngleAxisd(rr.transpose() * rotation).angle();
  return (x - position).norm();
}

}  // namespace teleop::model
