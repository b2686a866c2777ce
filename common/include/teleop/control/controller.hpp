#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "teleop/control/fuzzy_system.hpp"

namespace teleop::control {

using Vector = Eigen::VectorXd;

enum class Role { kLeader, kFollower };
const char* role_name(Role r);

/// The controller types of docs/controllers.md §2.
enum class ControllerType { kPD, kPdD, kPdDGamma, kPdDE, kAfpdD };
const std::vector<ControllerType>& all_controller_types();
const char* controller_type_name(ControllerType t);
/// nullopt for an unknown name.
std::optional<ControllerType> parse_controller_type(const std::string& name);
inline std::ostream& operator<<(std::ostream& os, ControllerType t) {
  return os << controller_type_name(t);
}

enum class EtaMode { kConstant, kEstimated };
enum class ForceTerms { kAuto, kOn, kOff };

struct ControllerParams {
  ControllerType type = ControllerType::kAfpdD;
  double kd = 5.0;   // N·m·s/rad, velocity coupling
  double kb = 10.0;  // N·m/rad, position coupling
  double B = 25.0;   // N·m·s/rad, local damping
  EtaMode eta_mode = EtaMode::kConstant;
  double eta_value = 0.7;      // constant mode
  double eta_mu = 0.5;         // estimated mode: |ḋ̂| clamp
  double eta_cutoff_hz = 1.0;  // estimated mode: low-pass of ḋ̂
  ForceTerms force_terms = ForceTerms::kAuto;
  double force_feedback_gain = 1.0;  // α
  FlsParams fls;
};

/// One tick's inputs. Pointers, not copies: the tick must not allocate.
struct ControlInputs {
  const Vector* q = nullptr;      // local joint position (rad)
  const Vector* qd = nullptr;     // local joint velocity (rad/s)
  const Vector* q_rx = nullptr;   // remote position as received (rad)
  const Vector* qd_rx = nullptr;  // remote velocity as received (rad/s)
  /// Jᵀ(q) (F̂ n̂): the local Jacobian transpose times the measured contact force along
  /// the environment's normal; the follower's own reading, or at the leader the
  /// follower's reading as received (N·m).
  const Vector* jt_measured_force = nullptr;
  /// ḋ of the channel the remote data travelled: the true value when the simulator knows
  /// it (NaN otherwise) and the estimate from measured delays (docs/controllers.md §3).
  double delay_rate_true = 0.0;
  double delay_rate_estimated = 0.0;
  double period = 0.001;  // control period h (s)
  /// FLS memberships handed over between the sides (batch simulator; null otherwise):
  /// the remote sample's, and where to put this tick's local ones.
  const FlsMemberships* fls_remote = nullptr;
  FlsMemberships* fls_local_out = nullptr;
  /// The remote side's wave variable per joint as received (√(N·m·rad/s) = √W·√s·…, the
  /// unit of √(2b) q̇; docs/control.md, "Wave variables"): zeros from a side that sends none.
  const Vector* wave_rx = nullptr;
  /// The remote side's energy as received (J): what its port put into the channel so far
  /// (the `tdpa` controller's passivity observer; 0 from the others).
  double energy_rx = 0.0;
};

/// τ = tau_held − kv q̇ − kp q + G(q): the held part is computed once a tick, the local
/// part is re-evaluated by the integrator at every stage (docs/simulation.md §2).
struct ControlOutputs {
  Vector tau_held;  // N·m
  Vector xi;        // the FLS term Ξ̂ inside tau_held (zeros when off)
  double kv = 0.0, kp = 0.0;
  double eta = 1.0;  // velocity factor used this tick
  /// The wave variable this side sends with its sample (zeros for a controller without one).
  Vector wave_tx;
  /// The energy this side sends with its sample (J; `tdpa`: its port's input energy so far).
  double energy_tx = 0.0;
  /// This side's port energy as its passivity observer sees it after the passivity controller
  /// (J; `tdpa`: W = E_in^remote − E_out, never below 0 with the controller on); NaN for a
  /// law without an observer.
  double energy_observed = std::numeric_limits<double>::quiet_NaN();
  void resize(int dof) {
    tau_held = Vector::Zero(dof);
    xi = Vector::Zero(dof);
    wave_tx = Vector::Zero(dof);
  }
};

/// One signature for every variant (ros2_control's update, libfranka's callback): the
/// built-in PddController and the types code outside the library registers
/// (teleop/config/registry.hpp; examples/custom_controller/). compute runs in the control tick:
/// it must not allocate, lock or throw.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual void compute(const ControlInputs& in, ControlOutputs& out) noexcept = 0;
  /// The common gains (controller.kd, kb, B, …): the runtime's safe-hold holds with
  /// kd + B and kb, the leader renders force_feedback_gain when force_terms_on().
  virtual const ControllerParams& params() const noexcept = 0;
  /// Whether the force terms of docs/controllers.md §1 are part of τ.
  virtual bool force_terms_on() const noexcept = 0;
  /// The FLS, when the variant has one (for inspection).
  virtual const FuzzyCompensator* fuzzy() const noexcept { return nullptr; }
};

/// The PD-like + damping family of docs/controllers.md §1–2 (paper eqs. 6, 7, 13–17): one
/// law with the table's switches for k_d, η, the force terms and the FLS term.
///   τ = k_d (η q̇_j^d − q̇) + k_b (q_j^d − q) − B q̇ + G(q) + [force terms] + [Ξ̂]
class PddController final : public Controller {
 public:
  /// Throws InputError (exit 2) on parameters no variant accepts (config time).
  PddController(Role role, int dof, const ControllerParams& p);
  void compute(const ControlInputs& in, ControlOutputs& out) noexcept override;
  ControllerType type() const noexcept { return p_.type; }
  const ControllerParams& params() const noexcept override { return p_; }
  const FuzzyCompensator* fuzzy() const noexcept override { return fls_ ? &*fls_ : nullptr; }

  /// What the table resolves to for this type (exposed for `teleop check` and tests).
  double effective_kd() const noexcept { return kd_; }
  bool force_terms_on() const noexcept override { return force_on_; }

 private:
  enum class EtaSource { kUnity, kGamma, kConfigConstant, kConfigEstimated };
  double eta(const ControlInputs& in) const noexcept;

  Role role_;
  int dof_;
  ControllerParams p_;
  double kd_;
  EtaSource eta_source_;
  bool force_on_;
  double force_gain_;  // +1 at the follower, −α at the leader (F_h^* = −α F̂_e^d)
  std::optional<FuzzyCompensator> fls_;
  Vector error_;  // FLS error signal, sized once
};

/// The factory of the built-in types: the variant from p.type. Any type by name, built-in
/// or registered: config::Registry (teleop/config/registry.hpp).
std::unique_ptr<PddController> make_controller(Role role, int dof, const ControllerParams& p);

/// Low-passed derivative of a measured delay (η "estimated" mode, docs/controllers.md §3).
class DelayRateEstimator {
 public:
  explicit DelayRateEstimator(double cutoff_hz) : cutoff_hz_(cutoff_hz) {}
  /// Feeds one measurement (t and delay in s); returns the current ḋ̂.
  double update(double t, double measured_delay) noexcept;
  double value() const noexcept { return rate_; }
  void reset() noexcept { have_last_ = false, rate_ = 0.0; }

 private:
  double cutoff_hz_;
  bool have_last_ = false;
  double last_t_ = 0.0, last_d_ = 0.0, rate_ = 0.0;
  double gain_dt_ = -1.0, gain_ = 0.0;  // the low-pass gain for the last step size
};

}  // namespace teleop::control
