#include "teleop/config/scenario.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "teleop/config/limits.hpp"
#include "teleop/env/operator_model.hpp"
#include "teleop/model/planar_chain.hpp"
#include "teleop/util/file_input.hpp"
#include "teleop/util/number_text.hpp"

namespace teleop::config {

using nlohmann::json;

long Scenario::ticks() const { return std::lround(duration / control_period); }

const char* const kRosNamespaceForm =
    "a ROS 2 namespace: \"/\" or /name[/name…], each name of [A-Za-z0-9_], not starting with a "
    "digit, no \"__\"";

bool valid_ros_namespace(const std::string& ns) {
  if (ns == "/") return true;
  if (ns.size() < 2 || ns.size() > 200 || ns.front() != '/' || ns.back() == '/') return false;
  if (ns.find("//") != std::string::npos || ns.find("__") != std::string::npos) return false;
  char prev = '/';
  for (std::size_t i = 1; i < ns.size(); ++i) {
    const char c = ns[i];
    const bool word = std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    if (!word && c != '/') return false;
    if (prev == '/' && std::isdigit(static_cast<unsigned char>(c))) return false;
    prev = c;
  }
  return true;
}

namespace {

/// A URDF path resolved against the scenario's folder.
std::string resolve(const std::string& file, const std::string& base_dir) {
  const std::filesystem::path f(file);
  return f.is_absolute() ? f.string() : (std::filesystem::path(base_dir) / f).string();
}

/// robot.max_torque: N·m, one number for every joint or one per joint; absent: `fallback`.
Vector parse_max_torque(const JsonObject& o, int dof, const Vector& fallback) {
  const Range r = above(0.0, limits::kMaxActuatorLimit);
  if (!o.has("max_torque")) return fallback;
  if (o.raw("max_torque").is_number()) return Vector::Constant(dof, o.number("max_torque", r));
  return o.vector("max_torque", dof, r);
}

/// The actuators' limits of a side (docs/models.md §7): the joint torques, robot.max_torque
/// (`fallback` without it) within the model's own `model_limit`, and, at the leader,
/// robot.max_force.
sim::ActuatorLimits parse_actuator_limits(const JsonObject& o, const Vector& model_limit,
                                          const Vector& fallback, bool leader) {
  sim::ActuatorLimits a;
  a.torque =
      model_limit.cwiseMin(parse_max_torque(o, static_cast<int>(model_limit.size()), fallback));
  if (leader)
    a.force = o.number_or("max_force", RobotSpec::kDefaultMaxForce,
                          above(0.0, limits::kMaxActuatorLimit));
  return a;
}

RobotSpec parse_urdf_robot(const JsonObject& o, double gravity, const std::string& base_dir,
                           bool leader) {
  RobotSpec r;
  r.model = "urdf";
  r.urdf.file = resolve(o.string("file"), base_dir);
  r.urdf.base_link = o.string("base_link");
  r.urdf.tool_link = o.string("tool_link");
  if (o.has("damping")) r.urdf.damping = o.vector("damping", -1, in(0.0, limits::kMaxGain));
  r.urdf.gravity = model::Vector3(0.0, 0.0, -gravity);
  try {
    r.kdl = std::make_shared<const model::KdlChain>(r.urdf);
  } catch (const model::UrdfError& e) {
    // The element (file, link or joint) leads the message; the path names the key.
    const bool link = e.element().rfind("link", 0) == 0;
    const bool names_tool = link && e.element() == "link \"" + r.urdf.tool_link + "\"";
    const char* key = !link                                                ? "file"
                      : names_tool                                         ? "tool_link"
                      : e.element() == "link \"" + r.urdf.base_link + "\"" ? "base_link"
                                                                           : "file";
    throw ConfigError(o.path(key), e.what());
  } catch (const InputError& e) {  // KdlChain's damping check
    throw ConfigError(o.path("damping"), e.what());
  }
  if (r.kdl->dof() > limits::kMaxJoints)
    throw ConfigError(o.path("tool_link"),
                      "expected at most " + std::to_string(limits::kMaxJoints) +
                          " moving joints (the wire's bound), got " + std::to_string(r.kdl->dof()));
  for (const std::string& name : r.kdl->joint_names())
    if (name.size() > limits::kMaxNameBytes)
      throw ConfigError(o.path("file"), "joint \"" + name + "\": expected a name of at most " +
                                            std::to_string(limits::kMaxNameBytes) +
                                            " bytes (the device boundary's bound)");
  if (r.urdf.base_link.size() > limits::kMaxNameBytes)
    throw ConfigError(o.path("base_link"), "expected at most " +
                                               std::to_string(limits::kMaxNameBytes) +
                                               " bytes (the device boundary's frame_id bound)");
  r.limits = parse_actuator_limits(o, r.kdl->effort_limits(), r.kdl->effort_limits(), leader);
  o.done();
  return r;
}

RobotSpec parse_robot(const JsonObject& o, double gravity, const std::string& base_dir,
                      bool leader) {
  RobotSpec r;
  r.model = o.choice("model", {"planar2", "planar", "urdf"});
  if (r.model == "urdf") return parse_urdf_robot(o, gravity, base_dir, leader);
  const int n = r.model == "planar2" ? 2 : -1;
  r.params.m = o.vector("m", n, above(0.0, limits::kMaxMass));
  const int len = static_cast<int>(r.params.m.size());
  if (len > limits::kMaxJoints)
    throw ConfigError(o.path("m"), "expected at most " + std::to_string(limits::kMaxJoints) +
                                       " joints (the wire's bound), got " + std::to_string(len));
  r.params.l = o.vector("l", len, above(0.0, limits::kMaxLength));
  r.params.I = o.vector("I", len, in(0.0, limits::kMaxInertia));
  r.params.gravity = gravity;
  r.limits =
      parse_actuator_limits(o, Vector::Constant(len, std::numeric_limits<double>::infinity()),
                            Vector::Constant(len, RobotSpec::kDefaultPlanarMaxTorque), leader);
  o.done();
  return r;
}

SideSpec parse_side(const JsonObject& o, double gravity, const std::string& base_dir, bool leader) {
  SideSpec s;
  s.robot = parse_robot(o.object("robot"), gravity, base_dir, leader);
  s.q0 = o.vector("q0", s.robot.dof(), in(-limits::kMaxAngle, limits::kMaxAngle));
  o.done();
  return s;
}

control::FlsParams parse_fls(const JsonObject& o) {
  control::FlsParams f;
  f.sets_per_input = static_cast<int>(o.integer_or("sets_per_input", f.sets_per_input, 2, limits::kMaxFlsSets));
  auto range = [&](const char* key, double& lo, double& hi) {
    if (!o.has(key)) return;
    const Vector r = o.vector(key, 2, in(-1e6, 1e6));
    if (!(r[1] > r[0]))
      throw ConfigError(o.path(key), "expected [lo, hi] with hi > lo, got [" +
                                         util::number_text(r[0]) + ", " + util::number_text(r[1]) +
                                         "]");
    lo = r[0];
    hi = r[1];
  };
  range("velocity_range", f.velocity_lo, f.velocity_hi);
  range("position_range", f.position_lo, f.position_hi);
  if (o.has("gamma")) {
    const Vector g = o.vector("gamma", 2, in(0.0, limits::kMaxGain));
    f.gamma1 = g[0];
    f.gamma2 = g[1];
  }
  f.lambda = o.number_or("lambda", f.lambda, in(0.0, limits::kMaxGain));
  f.leakage = o.number_or("leakage", f.leakage, in(0.0, limits::kMaxGain));
  f.law = o.choice_or("law", "tracking", {"tracking", "lyapunov"}) == "tracking"
              ? control::AdaptationLaw::kTracking
              : control::AdaptationLaw::kLyapunov;
  o.done();
  return f;
}

// The parameters object of controller type `name` (controller.<name>, {} when absent) read
// by the type's configure, which returns the maker.
ControllerMaker configure_controller(const JsonObject& o, const ControllerEntry& e,
                                     const control::ControllerParams& c) {
  static const json kNone = json::object();
  const JsonObject params =
      o.has(e.name.c_str()) ? o.object(e.name.c_str()) : JsonObject(kNone, o.path(e.name.c_str()));
  ControllerMaker m = e.configure(params, c);
  params.done();
  return m;
}

control::ControllerParams parse_controller(const JsonObject& o, std::string& type) {
  control::ControllerParams c;
  const Registry& registry = Registry::global();
  type = o.string("type");
  if (!registry.controller(type))
    throw ConfigError(o.path("type"), "expected one of " +
                                          Registry::quoted(registry.controller_names()) +
                                          ", got \"" + type + "\"");
  if (auto builtin = control::parse_controller_type(type)) c.type = *builtin;
  c.kd = o.number("kd", in(0.0, limits::kMaxGain));
  c.kb = o.number("kb", above(0.0, limits::kMaxGain));
  c.B = o.number("B", in(0.0, limits::kMaxGain));
  if (o.has("eta")) {
    const JsonObject e = o.object("eta");
    if (e.choice("mode", {"constant", "estimated"}) == "constant") {
      c.eta_mode = control::EtaMode::kConstant;
      c.eta_value = e.number("value", above(0.0, limits::kMaxGain));
    } else {
      c.eta_mode = control::EtaMode::kEstimated;
      c.eta_mu = e.number("mu", kUnitOpen);
      c.eta_cutoff_hz = e.number("cutoff_hz", above(0.0, 1e6));
    }
    e.done();
  }
  const std::string ft = o.choice_or("force_terms", "auto", {"auto", "on", "off"});
  c.force_terms = ft == "auto" ? control::ForceTerms::kAuto
                  : ft == "on" ? control::ForceTerms::kOn
                               : control::ForceTerms::kOff;
  c.force_feedback_gain =
      o.number_or("force_feedback_gain", c.force_feedback_gain, in(0.0, 1e3));
  if (o.has("fls")) c.fls = parse_fls(o.object("fls"));
  // Every registered type's parameters object that is there is checked now, so that
  // `--controller NAME` cannot fail later; the configured type's even when absent.
  for (const std::string& name : registry.controller_names()) {
    const ControllerEntry& e = *registry.controller(name);
    if (!control::parse_controller_type(name) && (name == type || o.has(name.c_str())))
      configure_controller(o, e, c);
  }
  o.done();
  return c;
}

OperatorSpec parse_operator(const JsonObject& o, int dof, const std::string& base_dir) {
  OperatorSpec op;
  o.choice("type", {"impedance"});
  op.K = o.number("K", in(0.0, limits::kMaxGain));
  op.B = o.number("B", in(0.0, limits::kMaxGain));
  const JsonObject r = o.object("reference");
  op.reference.type = r.choice("type", {"sine", "replay"});
  if (op.reference.type == "sine") {
    op.reference.offset = r.vector("offset", dof, in(-limits::kMaxAngle, limits::kMaxAngle));
    op.reference.amplitude = r.vector("amplitude", dof, in(-limits::kMaxAngle, limits::kMaxAngle));
    op.reference.omega = r.number("omega", in(0.0, limits::kMaxOmega));
  } else {
    const std::filesystem::path f(r.string("file"));
    op.reference.file =
        f.is_absolute() ? f.string() : (std::filesystem::path(base_dir) / f).string();
    try {
      env::ReplayReference::from_csv(op.reference.file, dof);  // validated once, here
    } catch (const std::exception& e) {
      throw ConfigError(r.path("file"), std::string("expected a CSV of t, q_ref_1..q_ref_") +
                                            std::to_string(dof) + ": " + e.what());
    }
  }
  r.done();
  o.done();
  return op;
}

EnvironmentSpec parse_environment(const JsonObject& o) {
  EnvironmentSpec e;
  e.type = o.choice("type", {"wall", "plane", "none"});
  if (e.type == "plane") {
    env::PlaneParams& p = e.plane;
    const Vector n = o.vector("normal", 3, in(-1e3, 1e3));
    if (!(n.norm() > 1e-9))
      throw ConfigError(o.path("normal"), "expected a non-zero vector (the plane's normal)");
    p.normal = n / n.norm();
    p.point = o.vector("point", 3, in(-limits::kMaxLength, limits::kMaxLength));
    p.K = o.number("K", in(0.0, limits::kMaxGain));
    p.B = o.number("B", in(0.0, limits::kMaxGain));
    p.mu = o.number_or("mu", 0.0, in(0.0, 10.0));
    p.slip_velocity = o.number_or("slip_velocity", p.slip_velocity, above(0.0, 10.0));
    p.viscous = o.number_or("viscous", 0.0, in(0.0, limits::kMaxGain));
  } else if (e.type == "wall") {
    e.wall.axis = static_cast<int>(o.integer("axis", 0, 2));  // 0 = x, 1 = y, 2 = z
    e.wall.position = o.number("position", in(-limits::kMaxLength, limits::kMaxLength));
    e.wall.K = o.number("K", in(0.0, limits::kMaxGain));
    e.wall.B = o.number("B", in(0.0, limits::kMaxGain));
  }
  o.done();
  return e;
}

LossSpec parse_loss(const JsonObject& o) {
  LossSpec l;
  l.model = o.choice("model", {"none", "bernoulli", "gilbert_elliott"});
  if (l.model == "bernoulli") {
    l.p = o.number("p", kUnit);
  } else if (l.model == "gilbert_elliott") {
    l.p_good_to_bad = o.number("p_good_to_bad", kUnit);
    l.p_bad_to_good = o.number("p_bad_to_good", kUnit);
    l.loss_good = o.number_or("loss_good", 0.0, kUnit);
    l.loss_bad = o.number_or("loss_bad", 1.0, kUnit);
  }
  o.done();
  return l;
}

/// A trace profile's CSV, read and checked now so that a bad file is a configuration
/// error at `file` (exit 2), never a failure mid-run.
void parse_trace(const JsonObject& o, const std::string& base_dir, DelaySpec& d) {
  const std::filesystem::path f(o.string("file"));
  d.file = f.is_absolute() ? f.string() : (std::filesystem::path(base_dir) / f).string();
  try {
    d.trace = delay::read_trace_csv(d.file);
  } catch (const std::exception& e) {
    throw ConfigError(o.path("file"),
                      std::string("expected a CSV of t, delay (s; >= 2 rows, t increasing, "
                                  "delay >= 0): ") +
                          e.what());
  }
  d.trace_end = o.choice_or("end", "hold", {"hold", "loop"}) == "loop" ? delay::TraceEnd::kLoop
                                                                       : delay::TraceEnd::kHold;
}

/// An Ornstein–Uhlenbeck profile; its seed is the profile's `seed` (read by the caller).
void parse_ou(const JsonObject& o, DelaySpec& d) {
  delay::OuParams& p = d.ou;
  p.mean = o.number("mean", in(0.0, limits::kMaxDelay));
  p.sigma = o.number("sigma", in(0.0, limits::kMaxDelay));
  p.tau = o.number("tau", above(0.0, limits::kMaxDuration));
  p.min = o.number_or("min", 0.0, in(0.0, limits::kMaxDelay));
  p.max = o.number("max", in(0.0, limits::kMaxDelay));
  p.dt = o.number_or("dt", 1e-3, in(limits::kMinOuDt, limits::kMaxPeriod));
  const auto num = util::number_text;
  if (p.min > p.mean)
    throw ConfigError(o.path("min"),
                      "expected min <= mean, got min " + num(p.min) + " and mean " + num(p.mean));
  if (p.max < p.mean)
    throw ConfigError(o.path("max"),
                      "expected max >= mean, got max " + num(p.max) + " and mean " + num(p.mean));
}

DelaySpec parse_delay(const JsonObject& o, const std::string& base_dir) {
  DelaySpec d;
  const Registry& registry = Registry::global();
  d.type = o.string("type");
  const DelayEntry* custom = registry.delay(d.type);
  if (!custom && !Registry::builtin_delay(d.type))
    throw ConfigError(
        o.path("type"),
        "expected one of " + Registry::quoted(registry.delay_names()) + ", got \"" + d.type + "\"");
  if (custom) {
    // Read after the common keys, so that the type sees the profile's seed.
  } else if (d.type == "constant") {
    d.value = o.number("value", in(0.0, limits::kMaxDelay));
  } else if (d.type == "trace") {
    parse_trace(o, base_dir, d);
  } else if (d.type == "ou") {
    parse_ou(o, d);
  } else {
    d.mean = o.number("mean", in(0.0, limits::kMaxDelay));
    const size_t n = o.array_size("terms");
    if (n > static_cast<size_t>(limits::kMaxSineTerms))
      throw ConfigError(o.path("terms"), "expected at most " +
                                             std::to_string(limits::kMaxSineTerms) +
                                             " terms, got " + std::to_string(n));
    double amplitude_sum = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const JsonObject t = o.element("terms", i);
      delay::SineTerm term;
      term.amplitude = t.number("amplitude", in(-limits::kMaxDelay, limits::kMaxDelay));
      term.omega = t.number("omega", in(-limits::kMaxOmega, limits::kMaxOmega));
      term.phase = t.number_or("phase", 0.0, in(-1e3, 1e3));
      t.done();
      amplitude_sum += std::fabs(term.amplitude);
      d.terms.push_back(term);
    }
    if (d.mean - amplitude_sum < 0.0)
      throw ConfigError(o.path("mean"),
                        "expected mean >= sum of |amplitude| (a delay is never "
                        "negative), got mean " +
                            util::number_text(d.mean) + " and sum " +
                            util::number_text(amplitude_sum));
  }
  if (o.has("loss")) d.loss = parse_loss(o.object("loss"));
  d.duplicate = o.number_or("duplicate", 0.0, kUnit);
  d.seed = static_cast<std::uint64_t>(o.integer_or("seed", 1, 0, std::numeric_limits<long>::max()));
  d.ou.seed = d.seed;
  if (custom) d.custom = custom->configure(o, DelayContext{d.seed, base_dir});
  o.done();
  // One bound for every profile type: delay lines and channel queues are sized by it.
  const double reach = make_delay(d)->upper_bound();
  if (!(reach <= limits::kMaxDelay)) {
    std::ostringstream m;
    m << "the profile reaches a delay of " << util::number_text(reach) << " s; expected at most "
      << limits::kMaxDelay << " s";
    throw ConfigError(o.path("type"), m.str());
  }
  return d;
}

RuntimeSpec parse_runtime(const JsonObject& o) {
  RuntimeSpec r;
  r.clock_sync =
      o.choice_or("clock_sync", "synchronized", {"synchronized", "none"}) == "synchronized";
  r.watchdog_timeout =
      o.number_or("watchdog_timeout", r.watchdog_timeout, above(0.0, limits::kMaxRuntimeTime));
  r.rearm_time = o.number_or("rearm_time", r.rearm_time, in(0.0, limits::kMaxRuntimeTime));
  r.rearm_ramp = o.number_or("rearm_ramp", r.rearm_ramp, in(0.0, limits::kMaxRuntimeTime));
  r.history_depth = static_cast<int>(o.integer_or("history_depth", r.history_depth, 1, 10000));
  r.joint_limit = o.number_or("joint_limit", r.joint_limit, above(0.0, limits::kMaxAngle));
  r.velocity_limit = o.number_or("velocity_limit", r.velocity_limit, above(0.0, 1e4));
  r.position_step_limit =
      o.number_or("position_step_limit", r.position_step_limit, above(0.0, limits::kMaxAngle));
  r.force_limit = o.number_or("force_limit", r.force_limit, above(0.0, 1e6));
  r.max_clock_offset =
      o.number_or("max_clock_offset", r.max_clock_offset, in(0.0, limits::kMaxRuntimeTime));
  o.done();
  return r;
}

// device: the boundary (docs/config.md, "`device`").
DeviceSpec parse_device(const JsonObject& o) {
  DeviceSpec d;
  d.leader_external = o.choice_or("leader", "internal", {"internal", "external"}) == "external";
  d.follower_external =
      o.choice_or("follower", "internal", {"internal", "external"}) == "external";
  d.command_delay_ticks =
      static_cast<int>(o.integer_or("command_delay_ticks", d.command_delay_ticks, 0, 10));
  d.command_timeout =
      o.number_or("command_timeout", d.command_timeout, above(0.0, limits::kMaxRuntimeTime));
  d.state_timeout =
      o.number_or("state_timeout", d.state_timeout, above(0.0, limits::kMaxRuntimeTime));
  d.phase = o.number_or("phase", d.phase, in(0.0, 0.9));
  if (o.has("namespace")) {
    d.ros_namespace = o.string("namespace");
    if (!valid_ros_namespace(d.ros_namespace))
      throw ConfigError(o.path("namespace"), std::string("expected ") + kRosNamespaceForm);
  }
  d.joint_states_rate = o.number_or("joint_states_rate", d.joint_states_rate, in(0.0, 1000.0));
  o.done();
  return d;
}

// duration and control_period, and the ticks they make.
void parse_timing(const JsonObject& top, Scenario& s) {
  s.duration = top.number("duration", above(0.0, limits::kMaxDuration));
  s.control_period = top.number("control_period", in(limits::kMinPeriod, limits::kMaxPeriod));
  if (s.control_period > s.duration)
    throw ConfigError("control_period", "expected a period no longer than duration");
  if (s.ticks() > limits::kMaxTicks) {
    std::ostringstream m;
    m << "expected at most " << limits::kMaxTicks << " ticks (duration / control_period), got "
      << s.ticks() << "; shorten the run or lengthen the period";
    throw ConfigError("duration", m.str());
  }
}

env::ForceSensorParams parse_force_sensor(const JsonObject& f) {
  env::ForceSensorParams fs;
  fs.gain_error = f.number("gain_error", in(-10.0, 10.0));
  fs.offset = f.number("offset", in(-1e6, 1e6));
  fs.noise_std = f.number("noise_std", in(0.0, 1e6));
  fs.seed =
      static_cast<std::uint64_t>(f.integer_or("seed", 1, 0, std::numeric_limits<long>::max()));
  f.done();
  return fs;
}

// delay.forward and delay.backward (after duration).
void parse_delays(const JsonObject& d, const std::string& base_dir, Scenario& s) {
  s.forward = parse_delay(d.object("forward"), base_dir);
  s.backward = parse_delay(d.object("backward"), base_dir);
  // An OU path is evaluated segment by segment over the run (the exact |d'| of Theorem 1):
  // its grid steps are bounded like the ticks.
  for (const auto& [spec, key] : {std::pair{&s.forward, "delay.forward.dt"},
                                  std::pair{&s.backward, "delay.backward.dt"}}) {
    if (spec->type != "ou" || s.duration / spec->ou.dt <= static_cast<double>(limits::kMaxTicks))
      continue;
    std::ostringstream m;
    m << "expected at most " << limits::kMaxTicks << " grid steps over the run (duration / dt), got "
      << s.duration / spec->ou.dt << "; use a larger dt";
    throw ConfigError(key, m.str());
  }
  d.done();
}

// The cut task on the environment's plane (after environment).
sim::CutTask parse_cut(const JsonObject& c, const Scenario& s) {
  if (s.environment.type != "plane")
    throw ConfigError("cut", "expected environment.type \"plane\" (the line lies on the plane)");
  sim::CutTask t;
  t.start = c.vector("start", 3, in(-limits::kMaxLength, limits::kMaxLength));
  t.end = c.vector("end", 3, in(-limits::kMaxLength, limits::kMaxLength));
  if (!((t.end - t.start).norm() > 1e-6))
    throw ConfigError(c.path("end"), "expected an end at least 1 µm from start");
  t.normal = s.environment.plane.normal;
  t.force_threshold = c.number("force_threshold", in(0.0, 1e6));
  t.bin = c.number_or("bin", t.bin, above(1e-6, 1.0));
  if ((t.end - t.start).norm() / t.bin > 1e7)
    throw ConfigError(c.path("bin"), "expected at most 1e7 bins along the line");
  c.done();
  return t;
}

// security.dir, relative to the scenario's folder.
std::string parse_security_dir(const JsonObject& sec, const std::string& base_dir) {
  const std::filesystem::path dir = sec.string("dir");
  sec.done();
  return dir.empty() || dir.is_absolute() ? dir.string()
                                          : (std::filesystem::path(base_dir) / dir).string();
}

}  // namespace

Scenario parse_scenario(const json& j, const std::string& base_dir) {
  const JsonObject top(j, "");
  Scenario s;
  s.json = j;
  s.name = top.has("name") ? top.string("name") : std::string("scenario");
  parse_timing(top, s);
  s.physics_substeps =
      static_cast<int>(top.integer_or("physics_substeps", 5, 1, limits::kMaxSubsteps));
  s.gravity = top.number_or("gravity", 9.81, in(0.0, 100.0));
  s.leader = parse_side(top.object("leader"), s.gravity, base_dir, true);
  s.follower = parse_side(top.object("follower"), s.gravity, base_dir, false);
  if (s.leader.robot.dof() != s.follower.robot.dof())
    throw ConfigError(s.follower.robot.kdl ? "follower.robot.tool_link" : "follower.robot.m",
                      "expected the same number of joints as the leader (" +
                          std::to_string(s.leader.robot.dof()) + ")");
  s.controller = parse_controller(top.object("controller"), s.controller_type);
  s.op = parse_operator(top.object("operator"), s.dof(), base_dir);
  s.environment = parse_environment(top.object("environment"));
  if (top.has("force_sensor")) s.force_sensor = parse_force_sensor(top.object("force_sensor"));
  parse_delays(top.object("delay"), base_dir, s);
  if (top.has("stability")) {
    const JsonObject st = top.object("stability");
    s.stability_mu = st.number("mu", kUnitOpen);
    st.done();
  }
  if (top.has("runtime")) s.runtime = parse_runtime(top.object("runtime"));
  if (top.has("device")) s.device = parse_device(top.object("device"));
  if (top.has("cut")) s.cut = parse_cut(top.object("cut"), s);
  if (top.has("security")) s.security.dir = parse_security_dir(top.object("security"), base_dir);
  top.done();
  return s;
}

namespace {

/// Scenario::json with each file the scenario read (URDFs, the replay CSV, delay traces) as the
/// absolute path it was read from: the scenario.json that `teleop sim` and `teleop run` write
/// into their output directory then loads from there too (`teleop merge DIR` reads it).
void absolute_files_in_json(Scenario& s) {
  auto set = [](json& at, const char* a, const char* b, const std::string& file) {
    if (!at.is_object() || !at.contains(a) || !at[a].is_object()) return;
    json& o = b ? at[a][b] : at[a];
    if (o.is_object() && o.contains("file"))
      o["file"] = std::filesystem::absolute(file).lexically_normal().string();
  };
  for (const auto& [key, side] :
       {std::pair<const char*, const SideSpec*>{"leader", &s.leader}, {"follower", &s.follower}})
    if (side->robot.model == "urdf") set(s.json, key, "robot", side->robot.urdf.file);
  if (s.op.reference.type == "replay") set(s.json, "operator", "reference", s.op.reference.file);
  for (const auto& [key, d] :
       {std::pair<const char*, const DelaySpec*>{"forward", &s.forward}, {"backward", &s.backward}})
    if (d->type == "trace" && s.json.contains("delay")) set(s.json["delay"], key, nullptr, d->file);
}

}  // namespace

Scenario load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::string text;
  try {
    text = util::read_regular_file(path, "scenario file", util::kMaxConfigFileBytes);
  } catch (const std::runtime_error& e) {
    // read_regular_file's what() is "<path>: <reason>": the path becomes the error's path.
    const std::string w = e.what();
    throw ConfigError(path, w.rfind(path + ": ", 0) == 0 ? w.substr(path.size() + 2) : w);
  }
  json j = parse_config_json(text, path);
  try {
    for (const std::string& o : overrides) apply_override(j, o);
    const std::string base = std::filesystem::path(path).parent_path().string();
    Scenario s = parse_scenario(j, base.empty() ? "." : base);
    s.source = path;
    absolute_files_in_json(s);
    return s;
  } catch (const ConfigError& e) {
    throw e.in_file(path);
  }
}

std::unique_ptr<model::RobotModel> make_robot(const RobotSpec& spec) {
  if (spec.kdl) return spec.kdl->clone();
  if (spec.model == "planar2") return std::make_unique<model::Planar2>(spec.params);
  return std::make_unique<model::PlanarChain>(spec.params);
}

std::unique_ptr<delay::DelayProfile> make_delay(const DelaySpec& spec) {
  if (spec.custom) return spec.custom();
  if (spec.type == "constant") return std::make_unique<delay::ConstantDelay>(spec.value);
  if (spec.type == "trace")
    return std::make_unique<delay::TraceDelay>(spec.trace, spec.trace_end, spec.file);
  if (spec.type == "ou") return std::make_unique<delay::OuDelay>(spec.ou);
  return std::make_unique<delay::SinesDelay>(spec.mean, spec.terms);
}

ControllerMaker make_controller_maker(const Scenario& s, const std::string& type) {
  const Registry& registry = Registry::global();
  const ControllerEntry* e = registry.controller(type);
  if (!e)
    throw ConfigError("--controller", "expected one of " +
                                          Registry::quoted(registry.controller_names()) +
                                          ", got \"" + type + "\"");
  // The document was validated at load; read it again for this type's parameters.
  const JsonObject o(s.json.at("controller"), "controller");
  return configure_controller(o, *e, s.controller);
}

sim::PlantParts make_plant_parts(const Scenario& s, control::Role role) {
  const bool leader = role == control::Role::kLeader;
  const SideSpec& side = leader ? s.leader : s.follower;
  sim::PlantParts parts;
  parts.robot = make_robot(side.robot);
  parts.limits = side.robot.limits;
  if (leader) {
    std::unique_ptr<env::Reference> ref;
    const ReferenceSpec& r = s.op.reference;
    if (r.type == "sine")
      ref = std::make_unique<env::SineReference>(r.offset, r.amplitude, r.omega);
    else
      ref = env::ReplayReference::from_csv(r.file, s.dof());
    parts.op = std::make_unique<env::ImpedanceOperator>(env::ImpedanceParams{s.op.K, s.op.B},
                                                        std::move(ref));
    // The leader renders the follower's force along the follower's contact normal.
    if (s.environment.type == "wall")
      parts.force_direction = env::Wall(s.environment.wall).direction();
    else if (s.environment.type == "plane")
      parts.force_direction = env::Plane(s.environment.plane).direction();
  } else {
    if (s.environment.type == "wall")
      parts.environment = std::make_unique<env::Wall>(s.environment.wall);
    else if (s.environment.type == "plane")
      parts.environment = std::make_unique<env::Plane>(s.environment.plane);
    else
      parts.environment = std::make_unique<env::FreeSpace>();
    parts.sensor = std::make_unique<env::ForceSensor>(s.force_sensor);
  }
  return parts;
}

std::unique_ptr<sim::Endpoint> make_endpoint(const Scenario& s, control::Role role,
                                             const std::string& type) {
  const SideSpec& side = role == control::Role::kLeader ? s.leader : s.follower;
  sim::PlantParts parts = make_plant_parts(s, role);
  auto ctrl = make_controller_maker(s, type)(role, side.robot.dof());
  if (!ctrl) throw InputError("controller type " + type + ": the maker returned none");
  return std::make_unique<sim::Endpoint>(role, std::move(parts), std::move(ctrl), side.q0,
                                         s.control_period, s.physics_substeps);
}

std::unique_ptr<sim::Endpoint> make_device(const Scenario& s, control::Role role) {
  const SideSpec& side = role == control::Role::kLeader ? s.leader : s.follower;
  return std::make_unique<sim::Endpoint>(role, make_plant_parts(s, role), side.q0,
                                         s.control_period, s.physics_substeps);
}

sim::Simulation make_simulation(const Scenario& s, const std::string& type) {
  sim::SimulationSetup setup;
  setup.leader = make_endpoint(s, control::Role::kLeader, type);
  setup.follower = make_endpoint(s, control::Role::kFollower, type);
  setup.forward = make_delay(s.forward);
  setup.backward = make_delay(s.backward);
  setup.leader_kinematics = make_robot(s.leader.robot);
  setup.controller = type;
  setup.params = s.controller;
  setup.theorem1_bound = theorem1_bound(type, s.controller, s.stability_mu);
  setup.duration = s.duration;
  setup.period = s.control_period;
  setup.stability_mu = s.stability_mu;
  setup.cut = s.cut;
  if (s.device.leader_external) setup.leader_device = make_device(s, control::Role::kLeader);
  if (s.device.follower_external) setup.follower_device = make_device(s, control::Role::kFollower);
  setup.command_delay_ticks = s.device.command_delay_ticks;
  return sim::Simulation(std::move(setup));
}

}  // namespace teleop::config
