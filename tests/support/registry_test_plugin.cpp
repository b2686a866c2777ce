// Plugins for tests/unit/config/test_registry.cpp, one per TELEOP_TEST_PLUGIN variant: a good one
// (controller "plug_hold"), one built for another interface version, one without the entry
// points, one whose registration throws (a name that is taken); and for
// tests/system/test_channel_config.cpp one that counts its registrations.
#include <memory>

#include "teleop/config/registry.hpp"

namespace {

// Holds its position: τ = G(q) only (a controller that ignores the other side).
class HoldController final : public teleop::control::Controller {
 public:
  explicit HoldController(const teleop::control::ControllerParams& p) : p_(p) {}
  void compute(const teleop::control::ControlInputs&,
               teleop::control::ControlOutputs& out) noexcept override {
    out.tau_held.setZero();
    out.xi.setZero();
    out.kv = p_.B;
    out.kp = 0.0;
  }
  const teleop::control::ControllerParams& params() const noexcept override { return p_; }
  bool force_terms_on() const noexcept override { return false; }

 private:
  teleop::control::ControllerParams p_;
};

[[maybe_unused]] teleop::config::ControllerEntry hold_entry(const char* name) {
  teleop::config::ControllerEntry e;
  e.name = name;
  e.configure = [](const teleop::config::JsonObject&, const teleop::control::ControllerParams& c) {
    return teleop::config::ControllerMaker(
        [c](teleop::control::Role, int) -> std::unique_ptr<teleop::control::Controller> {
          return std::make_unique<HoldController>(c);
        });
  };
  return e;
}

}  // namespace

#if TELEOP_TEST_PLUGIN == 1
TELEOP_PLUGIN(registry) { registry.add_controller(hold_entry("plug_hold")); }
#elif TELEOP_TEST_PLUGIN == 2
extern "C" __attribute__((visibility("default"))) int teleop_plugin_abi() { return 999; }
extern "C" __attribute__((visibility("default"))) void teleop_register(
    teleop::config::Registry& registry) {
  registry.add_controller(hold_entry("plug_wrong_abi"));
}
#elif TELEOP_TEST_PLUGIN == 3
extern "C" __attribute__((visibility("default"))) int not_a_plugin() { return 0; }
#elif TELEOP_TEST_PLUGIN == 5
// Counts its registrations (tests/system/test_channel_config.cpp: the channel loads it once).
namespace {
int registrations = 0;
}
extern "C" __attribute__((visibility("default"))) int teleop_test_registrations() {
  return registrations;
}
TELEOP_PLUGIN(registry) {
  ++registrations;
  registry.add_controller(hold_entry("plug_count"));
}
#else
TELEOP_PLUGIN(registry) { registry.add_controller(hold_entry("p_d")); }
#endif
