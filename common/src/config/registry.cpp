#include "teleop/config/registry.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "teleop/config/limits.hpp"
#include "teleop/control/stability.hpp"
#include "teleop/control/tdpa_controller.hpp"
#include "teleop/control/wave_controller.hpp"
#include "teleop/util/error.hpp"

namespace teleop::config {
namespace {

const char* const kBuiltinDelays[] = {"constant", "sines", "trace", "ou"};
/// Hz: the wave filter's cut-off, at most the Nyquist rate of the 1 kHz loop.
constexpr double kMaxWaveFilterHz = 500.0;
using control::Vector;

bool valid_name(const std::string& n) {
  return !n.empty() && std::all_of(n.begin(), n.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
           c == '-';
  });
}

// The five built-in types: one class, the table of docs/controllers.md §2. They take no
// parameters object of their own (afpd_d's FLS is controller.fls, part of `common`).
ControllerEntry builtin(control::ControllerType t) {
  ControllerEntry e;
  e.name = control::controller_type_name(t);
  e.configure = [t](const JsonObject&, const control::ControllerParams& common) {
    control::ControllerParams p = common;
    p.type = t;
    return ControllerMaker(
        [p](control::Role role, int dof) -> std::unique_ptr<control::Controller> {
          return control::make_controller(role, dof, p);
        });
  };
  e.theorem1_bound = [t](const control::ControllerParams& common, double mu) {
    return control::theorem1_bound(t, common, mu);
  };
  return e;
}

// controller.wave (docs/config.md, "`controller`"): b one number or one per joint.
control::WaveParams wave_params(const JsonObject& params) {
  control::WaveParams w;
  constexpr Range kImpedance = above(0.0, limits::kMaxGain);
  if (params.has("b")) {
    if (params.raw("b").is_array())
      w.b = params.vector("b", -1, kImpedance);
    else
      w.b = Vector::Constant(1, params.number("b", kImpedance));
  }
  w.filter_hz = params.number_or("filter_hz", 0.0, in(0.0, kMaxWaveFilterHz));
  w.delay_gain = params.choice_or("delay_gain", "on", {"on", "off"}) == "on";
  return w;
}

// The baselines of docs/control.md, "Wave variables": passive for any constant delay, and
// with the gain for |ḋ| < 1; Theorem 1 does not apply (no theorem1_bound).
ControllerEntry wave_entry() {
  ControllerEntry e;
  e.name = "wave";
  e.passivity = PassivityBasis{
      "passivity of the wave transmission (Niemeyer & Slotine): any constant delay; a "
      "time-varying one with |d'| < 1 and the gain f^2 <= 1 - d' (controller.wave.delay_gain)",
      true};
  // Without the gain the transmission is passive for a constant delay only (Lozano, Chopra
  // & Spong 2002: a varying delay can generate energy), so check must not claim |d'| < 1.
  e.configured_passivity = [basis = *e.passivity](const JsonObject& params) {
    if (wave_params(params).delay_gain) return basis;
    return PassivityBasis{
        "passivity of the wave transmission (Niemeyer & Slotine): any constant delay; the "
        "variable-delay gain is off (controller.wave.delay_gain), so a time-varying delay is "
        "not covered",
        false};
  };
  e.configure = [](const JsonObject& params, const control::ControllerParams& common) {
    const control::WaveParams w = wave_params(params);
    if (w.b.size() > limits::kMaxJoints)
      throw ConfigError(params.path("b"),
                        "expected at most " + std::to_string(limits::kMaxJoints) + " entries");
    return ControllerMaker(
        [common, w](control::Role role, int dof) -> std::unique_ptr<control::Controller> {
          if (w.b.size() != 1 && w.b.size() != dof)
            throw ConfigError("controller.wave.b", "expected one number or " + std::to_string(dof) +
                                                       " (one per joint), got " +
                                                       std::to_string(w.b.size()));
          return std::make_unique<control::WaveController>(role, dof, common, w);
        });
  };
  return e;
}

// controller.tdpa (docs/control.md, "TDPA"): the architecture and whether the passivity
// controller acts ("off": the observers only, to see what it prevents).
ControllerEntry tdpa_entry() {
  ControllerEntry e;
  e.name = "tdpa";
  e.passivity = PassivityBasis{
      "passivity of each port by the time-domain passivity controller (Ryu, Artigas & "
      "Preusche 2010): any delay, constant or varying",
      true};
  // The observers alone (passivity_controller off) enforce nothing: no delay is covered.
  e.configured_passivity = [basis = *e.passivity](const JsonObject& params) {
    if (params.choice_or("passivity_controller", "on", {"on", "off"}) == "on") return basis;
    return PassivityBasis{
        "nothing: the passivity controller is off (controller.tdpa.passivity_controller), the "
        "observers alone enforce no passivity",
        false, false};
  };
  e.configure = [](const JsonObject& params, const control::ControllerParams& common) {
    params.choice_or("architecture", "position-position", {"position-position"});
    const bool on = params.choice_or("passivity_controller", "on", {"on", "off"}) == "on";
    return ControllerMaker(
        [common, on](control::Role, int dof) -> std::unique_ptr<control::Controller> {
          return std::make_unique<control::TdpaController>(dof, common, on);
        });
  };
  return e;
}

}  // namespace

Registry::Registry() {
  for (control::ControllerType t : control::all_controller_types())
    controllers_.push_back(builtin(t));
  controllers_.push_back(wave_entry());
  controllers_.push_back(tdpa_entry());
}

Registry& Registry::global() {
  static Registry r;
  return r;
}

void Registry::add_controller(ControllerEntry entry) {
  if (!valid_name(entry.name))
    throw InputError("controller type name '" + entry.name +
                     "': expected letters, digits, '_' or '-'");
  if (controller(entry.name))
    throw InputError("controller type '" + entry.name + "' is registered already");
  if (!entry.configure)
    throw InputError("controller type '" + entry.name + "': no configure function");
  controllers_.push_back(std::move(entry));
}

void Registry::add_delay(DelayEntry entry) {
  if (!valid_name(entry.name))
    throw InputError("delay type name '" + entry.name + "': expected letters, digits, '_' or '-'");
  if (builtin_delay(entry.name) || delay(entry.name))
    throw InputError("delay type '" + entry.name + "' is registered already");
  if (!entry.configure) throw InputError("delay type '" + entry.name + "': no configure function");
  delays_.push_back(std::move(entry));
}

const ControllerEntry* Registry::controller(const std::string& name) const {
  for (const ControllerEntry& e : controllers_)
    if (e.name == name) return &e;
  return nullptr;
}

const DelayEntry* Registry::delay(const std::string& name) const {
  for (const DelayEntry& e : delays_)
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<std::string> Registry::controller_names() const {
  std::vector<std::string> names;
  for (const ControllerEntry& e : controllers_) names.push_back(e.name);
  return names;
}

std::vector<std::string> Registry::delay_names() const {
  std::vector<std::string> names(std::begin(kBuiltinDelays), std::end(kBuiltinDelays));
  for (const DelayEntry& e : delays_) names.push_back(e.name);
  return names;
}

bool Registry::builtin_delay(const std::string& name) {
  return std::find(std::begin(kBuiltinDelays), std::end(kBuiltinDelays), name) !=
         std::end(kBuiltinDelays);
}

std::string Registry::quoted(const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "\"" : ", \"") + n + "\"";
  return list;
}

void Registry::load_plugin(const std::string& path) {
  std::error_code ec;
  const std::string canonical = std::filesystem::weakly_canonical(path, ec).string();
  const std::string key = ec ? path : canonical;
  if (std::find(plugins_.begin(), plugins_.end(), key) != plugins_.end()) return;
  // dlopen searches the library path for a bare name; a plugin is named by its file.
  const std::string file = path.find('/') == std::string::npos ? "./" + path : path;
  // RTLD_NOW: a missing symbol is an error here, not a crash mid-run. RTLD_LOCAL: the
  // plugin's symbols stay its own. Never closed: the registry keeps its functions.
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) throw InputError("plugin " + path + ": " + ::dlerror());
  using AbiFn = int (*)();
  using RegisterFn = void (*)(Registry&);
  auto abi = reinterpret_cast<AbiFn>(::dlsym(handle, "teleop_plugin_abi"));
  auto reg = reinterpret_cast<RegisterFn>(::dlsym(handle, "teleop_register"));
  if (!abi || !reg)
    throw InputError("plugin " + path +
                     ": no teleop_plugin_abi/teleop_register (define them with "
                     "TELEOP_PLUGIN, teleop/config/registry.hpp)");
  if (abi() != kPluginAbi)
    throw InputError("plugin " + path + ": built for plugin interface " + std::to_string(abi()) +
                     ", this program has " + std::to_string(kPluginAbi) +
                     " (rebuild it against this teleop)");
  try {
    reg(*this);
  } catch (const std::exception& e) {
    throw InputError("plugin " + path + ": teleop_register: " + e.what());
  }
  plugins_.push_back(key);
}

void load_plugins(const std::vector<std::string>& paths) {
  for (const std::string& p : paths) Registry::global().load_plugin(p);
}

double theorem1_bound(const std::string& type, const control::ControllerParams& common, double mu) {
  const ControllerEntry* e = Registry::global().controller(type);
  if (!e)
    throw ConfigError("--controller", "expected one of " +
                                          Registry::quoted(Registry::global().controller_names()) +
                                          ", got \"" + type + "\"");
  return e->theorem1_bound ? e->theorem1_bound(common, mu)
                           : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace teleop::config
