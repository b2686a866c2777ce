#pragma once

// Extension points (docs/architecture.md, "Extension points"; docs/config.md, "Plugins"):
// controller types and delay-profile types by name. A scenario's controller.type and
// delay.forward/backward.type, and `--controller NAME`, are looked up here. The built-in
// controllers (the five of docs/controllers.md §2) are entries like any other; the built-in
// delay types (constant, sines, trace, ou) are read by the scenario parser itself and only
// reserve their names here.
//
// Code outside the library adds types in one of two ways:
//   - a plugin: a shared library with TELEOP_PLUGIN(registry) { registry.add_controller(…); }
//     (built with teleop_add_plugin() of the installed package), loaded with `--plugin PATH`
//     by teleop sim/run/check/merge and the three programs (load_plugin below);
//   - linking: a program of its own calls Registry::global().add_controller(…) before it
//     loads a scenario.
// Registration is configuration time: not thread-safe, before any scenario is loaded.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "teleop/config/json_reader.hpp"
#include "teleop/control/controller.hpp"
#include "teleop/delay/delay_profile.hpp"

namespace teleop::config {

/// Builds one side's controller of a configured type, dof joints. Called once per side
/// when a run is set up (never in the control loop). Throws on what cannot be built.
/// What a type's stability rests on when it is not Theorem 1 (the passivity-based baselines of
/// docs/control.md): `teleop check` prints `text` and checks the delay profiles against it.
struct PassivityBasis {
  std::string text;  // one line, e.g. "passivity of the wave transmission (any constant delay)"
  /// A time-varying delay is covered only with |ḋ| < 1 on both channels (the wave gain
  /// f² ≤ 1 − ḋ); false: only a constant delay is covered.
  bool covers_rate_below_one = false;
  /// False: no delay is covered (the mechanism that enforces passivity is configured off).
  bool covers_constant = true;
};

using ControllerMaker =
    std::function<std::unique_ptr<control::Controller>(control::Role role, int dof)>;

struct ControllerEntry {
  /// controller.type and `--controller` (letters, digits, '_', '-'): also the key of the
  /// type's results in summary.json and the name of its CSV.
  std::string name;
  /// Configuration time: reads the type's own parameters (the object controller.<name>, an
  /// empty object when the file has none) and returns the maker. `common` holds the gains
  /// every type is given (controller.kd, kb, B, eta, force_terms, force_feedback_gain; the
  /// runtime's safe-hold uses kd + B and kb, docs/runtime.md). Throws ConfigError naming the
  /// path (params.path("key")) on a bad value; unknown keys are reported after it returns.
  std::function<ControllerMaker(const JsonObject& params, const control::ControllerParams& common)>
      configure;
  /// Theorem 1's bound on the delay (s, docs/controllers.md §6) for these gains and μ.
  /// Empty when the theorem does not cover the type: the stability check then fails with
  /// the reason "Theorem 1 gives no bound for this controller type".
  std::function<double(const control::ControllerParams& common, double mu)> theorem1_bound;
  /// Set for a type whose stability rests on passivity instead (then theorem1_bound is empty).
  std::optional<PassivityBasis> passivity;
  /// The basis for the type's parameters (the object controller.<name>, {} when absent) when
  /// they narrow `passivity` (the wave gain off, the TDPA controller off); empty: `passivity`
  /// whatever the parameters. Configuration time only; the parameters were validated.
  std::function<PassivityBasis(const JsonObject& params)> configured_passivity;
};

/// What a delay type's configure gets besides its keys.
struct DelayContext {
  std::uint64_t seed = 1;  // the profile's `seed` (also of the channel's loss draws)
  std::string base_dir;    // the scenario file's folder, for relative file names
};

/// Builds a configured profile; called for every run and direction, and by the channel.
using DelayMaker = std::function<std::unique_ptr<delay::DelayProfile>()>;

struct DelayEntry {
  std::string name;  // delay.<direction>.type
  /// Configuration time: reads the type's keys from the profile object itself
  /// (delay.forward, beside type, loss, duplicate and seed, which the parser reads) and
  /// returns the maker. Throws ConfigError naming the path; unknown keys are reported
  /// after it returns.
  std::function<DelayMaker(const JsonObject& profile, const DelayContext& context)> configure;
};

/// The version of this interface a plugin was compiled against; a plugin of another
/// version is refused (the entries cross the library boundary as C++ objects).
/// 2: ControllerEntry::passivity. 3: ControllerEntry::configured_passivity,
/// PassivityBasis::covers_constant.
constexpr int kPluginAbi = 3;

class Registry {
 public:
  /// A registry with the built-in types.
  Registry();
  virtual ~Registry() = default;
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  /// The process's registry: what scenarios, `teleop` and the programs use.
  static Registry& global();

  // Virtual so that a plugin's call runs the host program's code on the host's registry.
  /// Throws InputError (exit 2) for a malformed or taken name, or no configure.
  virtual void add_controller(ControllerEntry entry);
  virtual void add_delay(DelayEntry entry);

  /// nullptr for an unknown name.
  const ControllerEntry* controller(const std::string& name) const;
  /// nullptr for a built-in or an unknown name.
  const DelayEntry* delay(const std::string& name) const;
  /// Built-ins first (the order of docs/controllers.md §2), then in registration order.
  std::vector<std::string> controller_names() const;
  std::vector<std::string> delay_names() const;
  static bool builtin_delay(const std::string& name);
  /// "\"p_d\", \"pd_d\", …": for the messages of errors.
  static std::string quoted(const std::vector<std::string>& names);

  /// Loads a plugin (a shared library made with TELEOP_PLUGIN) and lets it register into
  /// this registry. Loading the same file again does nothing. Throws InputError (exit 2)
  /// naming the file: not loadable (dlerror), no teleop_register, another kPluginAbi, or
  /// what the plugin's registration threw.
  void load_plugin(const std::string& path);

 private:
  std::vector<ControllerEntry> controllers_;
  std::vector<DelayEntry> delays_;
  std::vector<std::string> plugins_;  // canonical paths loaded
};

/// Loads each of `paths` into Registry::global(); the same errors as load_plugin.
void load_plugins(const std::vector<std::string>& paths);

/// Theorem 1's bound for the registered controller type `type` (NaN when it has none).
/// Throws ConfigError at `--controller` for an unknown type.
double theorem1_bound(const std::string& type, const control::ControllerParams& common, double mu);

}  // namespace teleop::config

/// Defines a plugin's entry points: the body registers the plugin's types into `registry`
/// (a teleop::config::Registry&), e.g.
///   TELEOP_PLUGIN(registry) { registry.add_controller({"spring", configure, {}}); }
/// Register into the given registry only: a plugin that links the library has a
/// Registry::global() of its own, which the programs never read.
#define TELEOP_PLUGIN(registry)                                               \
  extern "C" __attribute__((visibility("default"))) int teleop_plugin_abi() { \
    return ::teleop::config::kPluginAbi;                                      \
  }                                                                           \
  extern "C" __attribute__((visibility("default"))) void teleop_register(     \
      ::teleop::config::Registry& registry)
