#include <memory>
#include <teleop/config/limits.hpp>

#include "custom_types.hpp"

namespace custom {
namespace {

using teleop::control::ControlInputs;
using teleop::control::ControllerParams;
using teleop::control::ControlOutputs;

// The framework adds G(q) and applies the local part −kv q̇ − kp q at every integrator
// stage (ControlOutputs): the held part is k q_j^d.
class SpringController final : public teleop::control::Controller {
 public:
  SpringController(const ControllerParams& common, double stiffness, double damping)
      : common_(common), k_(stiffness), b_(damping) {}
  void compute(const ControlInputs& in, ControlOutputs& out) noexcept override {
    out.tau_held.noalias() = k_ * *in.q_rx;  // sized once by the endpoint: no allocation
    out.xi.setZero();
    out.kv = b_;
    out.kp = k_;
    out.eta = 0.0;
  }
  const ControllerParams& params() const noexcept override { return common_; }
  bool force_terms_on() const noexcept override { return false; }

 private:
  ControllerParams common_;
  double k_, b_;
};

}  // namespace

void register_types(teleop::config::Registry& r) {
  r.add_controller(spring_controller());
  r.add_delay(triangle_delay());
}

teleop::config::ControllerEntry spring_controller() {
  teleop::config::ControllerEntry e;
  e.name = "spring";
  // Configuration time: read and check controller.spring; errors name the path.
  e.configure = [](const teleop::config::JsonObject& p, const ControllerParams& common) {
    namespace cfg = teleop::config;
    const double k = p.number_or("stiffness", common.kb, cfg::above(0.0, cfg::limits::kMaxGain));
    const double b = p.number_or("damping", common.B, cfg::in(0.0, cfg::limits::kMaxGain));
    return teleop::config::ControllerMaker(
        [common, k, b](teleop::control::Role, int) -> std::unique_ptr<teleop::control::Controller> {
          return std::make_unique<SpringController>(common, k, b);
        });
  };
  // No theorem1_bound: Theorem 1 is stated for the paper's law; `teleop check` and
  // summary.json say so instead of a number.
  return e;
}

}  // namespace custom
