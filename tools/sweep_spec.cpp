#include "sweep_spec.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "commands.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::tools::sweep {
namespace {

using config::ConfigError;
using config::JsonObject;
using nlohmann::json;

std::string fnv1a(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '.' && c != '-')
      return false;
  return true;
}

/// A list value: a finite number, a string without ',' '"' or a newline, or a bool.
void check_list_value(const json& v, const std::string& where) {
  if (v.is_number() && std::isfinite(v.get<double>())) return;
  if (v.is_boolean()) return;
  if (v.is_string() && v.get<std::string>().find_first_of(",\"\n\r") == std::string::npos) return;
  throw ConfigError(where,
                    "expected a finite number, a bool or a string without , \" or "
                    "newline, got " +
                        config::describe_json(v));
}

/// 12 significant digits: a grid's 0.30000000000000004 is 0.3 in the table and the run.
double round12(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", x);
  return std::strtod(buf, nullptr);
}

void parse_range(const JsonObject& r, Axis& a) {
  a.is_range = true;
  a.from = r.number("from", config::in(-1e9, 1e9));
  a.to = r.number("to", config::in(-1e9, 1e9));
  a.log = r.choice_or("scale", "linear", {"linear", "log"}) == "log";
  const long steps = r.integer("steps", 1, kMaxAxisValues);
  r.done();
  if (a.log && (a.from <= 0 || a.to <= 0))
    throw ConfigError(r.path("from"), "a log range needs from > 0 and to > 0");
  for (long i = 0; i < steps; ++i) {
    const double u = steps == 1 ? 0.0 : static_cast<double>(i) / static_cast<double>(steps - 1);
    a.values.emplace_back(
        round12(a.log ? a.from * std::pow(a.to / a.from, u) : a.from + (a.to - a.from) * u));
  }
}

Axis parse_axis(const JsonObject& o) {
  Axis a;
  if (o.has("paths")) {
    const json& ps = o.raw("paths");
    if (!ps.is_array() || ps.empty() || ps.size() > 16)
      throw ConfigError(o.path("paths"), "expected an array of 1 to 16 path strings");
    for (const json& p : ps) {
      if (!p.is_string()) throw ConfigError(o.path("paths"), "expected path strings");
      a.paths.push_back(p.get<std::string>());
    }
  } else {
    a.paths.push_back(o.string("path"));
  }
  for (const std::string& p : a.paths)
    if (p.empty() || p.find('=') != std::string::npos)
      throw ConfigError(o.path("path"), "expected a dotted config path, got \"" + p + "\"");
  a.name = o.has("name") ? o.string("name") : a.paths.front();
  if (!valid_name(a.name))
    throw ConfigError(o.path("name"),
                      "expected 1-64 letters, digits, '_', '.' or '-', got \"" + a.name + "\"");
  if (o.has("values") == o.has("range"))
    throw ConfigError(o.path("values"), "expected exactly one of \"values\" and \"range\"");
  if (o.has("range")) {
    parse_range(o.object("range"), a);
  } else {
    const json& vs = o.raw("values");
    if (!vs.is_array() || vs.empty() || static_cast<long>(vs.size()) > kMaxAxisValues)
      throw ConfigError(o.path("values"), "expected an array of 1 to 100000 values");
    for (size_t i = 0; i < vs.size(); ++i)
      check_list_value(vs[i], o.path("values") + "." + std::to_string(i));
    a.values.assign(vs.begin(), vs.end());
  }
  o.done();
  return a;
}

std::vector<Axis> parse_axes(const JsonObject& top) {
  const size_t n = top.array_size("axes");
  if (n < 1 || n > kMaxAxes) throw ConfigError("axes", "expected 1 to 16 axes");
  std::vector<Axis> axes;
  std::set<std::string> names = {"index", "controller", "verdict", "reason"};
  for (size_t i = 0; i < n; ++i) {
    axes.push_back(parse_axis(top.element("axes", i)));
    if (!names.insert(axes.back().name).second)
      throw ConfigError("axes." + std::to_string(i) + ".name",
                        "\"" + axes.back().name + "\" names another column already");
  }
  return axes;
}

std::vector<std::string> parse_strings(const JsonObject& top, const char* key) {
  std::vector<std::string> out;
  if (!top.has(key)) return out;
  const json& a = top.raw(key);
  if (!a.is_array()) throw ConfigError(top.path(key), "expected an array of strings");
  for (const json& s : a) {
    if (!s.is_string()) throw ConfigError(top.path(key), "expected an array of strings");
    out.push_back(s.get<std::string>());
  }
  return out;
}

void parse_verdict(const JsonObject& top, VerdictParams& v) {
  if (!top.has("verdict")) return;
  const JsonObject o = top.object("verdict");
  v.window = o.number_or("window", v.window, config::above(0, 86400));
  v.growth = o.number_or("growth", v.growth, config::in(1, 1e6));
  v.error_limit = o.number_or("error_limit", v.error_limit, config::above(0, 1e6));
  v.velocity_limit = o.number_or("velocity_limit", v.velocity_limit, config::above(0, 1e6));
  v.floor = o.number_or("floor", v.floor, config::in(0, 1));
  o.done();
}

void parse_sampling(const JsonObject& top, Spec& s) {
  if (!top.has("sampling")) return;
  const JsonObject o = top.object("sampling");
  s.sampling = o.choice("mode", {"grid", "random", "lhs"});
  if (s.sampling != "grid") {
    s.samples = o.integer("samples", 1, kMaxPoints);
    s.seed = static_cast<std::uint64_t>(o.integer_or("seed", 1, 0, 1L << 53));
  }
  o.done();
}

}  // namespace

namespace {

/// splitmix64: a small portable generator, so a seed gives the same samples everywhere.
struct Rng {
  std::uint64_t x;
  std::uint64_t next() {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
};

json draw_value(const Axis& a, double u) {
  if (!a.is_range) {
    const size_t n = a.values.size();
    return a.values[std::min(n - 1, static_cast<size_t>(u * static_cast<double>(n)))];
  }
  return round12(a.log ? a.from * std::pow(a.to / a.from, u) : a.from + (a.to - a.from) * u);
}

/// random: independent uniform draws; lhs: one draw in each of `samples` strata per axis,
/// the strata in a random order (a Latin hypercube).
void draw_samples(Spec& s) {
  Rng rng{s.seed};
  const size_t n = static_cast<size_t>(s.samples);
  s.drawn.assign(n, std::vector<json>(s.axes.size()));
  for (size_t a = 0; a < s.axes.size(); ++a) {
    std::vector<size_t> stratum(n);
    for (size_t i = 0; i < n; ++i) stratum[i] = i;
    for (size_t i = n; s.sampling == "lhs" && i > 1; --i)
      std::swap(stratum[i - 1], stratum[rng.next() % i]);
    for (size_t i = 0; i < n; ++i) {
      const double u = s.sampling == "lhs" ? (static_cast<double>(stratum[i]) + rng.uniform()) /
                                                 static_cast<double>(n)
                                           : rng.uniform();
      s.drawn[i][a] = draw_value(s.axes[a], u);
    }
  }
}

config::Scenario scenario_with(const Spec& s, const std::vector<std::string>& more) {
  json j = s.base;
  for (const std::string& o : s.sets) config::apply_override(j, o);
  for (const std::string& o : more) config::apply_override(j, o);
  return config::parse_scenario(j, s.base_dir);
}

std::vector<std::string> assignments(const Axis& a, const json& v) {
  std::vector<std::string> out;
  for (const std::string& p : a.paths) out.push_back(p + "=" + v.dump());  // JSON syntax
  return out;
}

/// Every value of every axis (a range's ends when sampled) on the base scenario, and every
/// controller type once: bad input fails here, before any point runs.
void validate(const Spec& s) {
  config::Scenario base;
  try {
    base = scenario_with(s, {});
  } catch (const ConfigError& e) {
    throw ConfigError("base", s.base_file + " with the spec's set: " + e.what());
  }
  if (base.duration < 2 * s.verdict.window)
    throw ConfigError("verdict.window", "the base scenario's duration " +
                                            std::to_string(base.duration) +
                                            " s is shorter than two windows");
  for (const std::string& t : s.controllers) {
    try {
      config::make_simulation(base, t);
    } catch (const ConfigError& e) {
      throw ConfigError("controllers", t + ": " + e.what());
    }
  }
  for (const Axis& a : s.axes) {
    std::vector<json> check = a.values;
    if (a.is_range && s.sampling != "grid") check = {json(a.from), json(a.to)};
    for (const json& v : check) {
      try {
        scenario_with(s, assignments(a, v));
      } catch (const ConfigError& e) {
        throw ConfigError("axis " + a.name, "value " + value_text(v) + ": " + e.what());
      }
    }
  }
}

void read_base(const JsonObject& top, Spec& s) {
  const std::string base = top.string("base");
  const std::filesystem::path dir = std::filesystem::path(s.file).parent_path();
  s.base_file = std::filesystem::path(base).is_absolute() ? base : (dir / base).string();
  std::string text;
  try {
    text = util::read_regular_file(s.base_file, "base scenario", util::kMaxConfigFileBytes);
  } catch (const std::runtime_error& e) {
    throw ConfigError(top.path("base"), e.what());
  }
  s.base = config::parse_config_json(text, s.base_file);
  const std::string bd = std::filesystem::path(s.base_file).parent_path().string();
  s.base_dir = bd.empty() ? "." : bd;
  s.hash = fnv1a(s.doc.dump() + "\n" + text);
}

}  // namespace

long Spec::per_controller() const {
  if (sampling != "grid") return samples;
  long n = 1;
  for (const Axis& a : axes) n *= static_cast<long>(a.values.size());  // ≤ 1e5^16: checked
  return n;
}

Spec load_spec(const std::string& path) {
  Spec s;
  s.file = path;
  std::string text;
  try {
    text = util::read_regular_file(path, "sweep spec", util::kMaxConfigFileBytes);
  } catch (const std::runtime_error& e) {
    throw ConfigError("", e.what());
  }
  s.doc = config::parse_config_json(text, path);
  const JsonObject top(s.doc, "");
  read_base(top, s);
  s.sets = parse_strings(top, "set");
  std::string controllers = s.base.value("controller", json::object()).value("type", "");
  if (top.has("controllers")) {
    const json& c = top.raw("controllers");
    controllers = c.is_string() ? c.get<std::string>() : "";
    if (!c.is_string())
      for (const std::string& t : parse_strings(top, "controllers"))
        controllers += (controllers.empty() ? "" : ",") + t;
  }
  s.controllers = controller_list(controllers, controllers);
  s.axes = parse_axes(top);
  parse_sampling(top, s);
  parse_verdict(top, s.verdict);
  top.done();
  double grid = 1;  // in double: the product of 16 axes overflows a long
  for (const Axis& a : s.axes) grid *= static_cast<double>(a.values.size());
  if (s.sampling == "grid" && grid * static_cast<double>(s.controllers.size()) > kMaxPoints)
    throw ConfigError("axes", "the grid has " + std::to_string(grid * s.controllers.size()) +
                                  " points (axes x controllers), above the bound of 1000000");
  if (s.sampling != "grid" && s.samples * static_cast<long>(s.controllers.size()) > kMaxPoints)
    throw ConfigError("sampling.samples", "samples x controllers above the bound of 1000000");
  if (s.sampling != "grid") draw_samples(s);
  validate(s);
  return s;
}

Point point_at(const Spec& s, long index) {
  Point p;
  p.index = index;
  const long per = s.per_controller();
  p.controller = s.controllers[static_cast<size_t>(index / per)];
  long g = index % per;
  p.values.resize(s.axes.size());
  if (s.sampling != "grid") {
    for (size_t a = 0; a < s.axes.size(); ++a) p.values[a] = &s.drawn[static_cast<size_t>(g)][a];
    return p;
  }
  for (size_t a = s.axes.size(); a-- > 0;) {  // the last axis fastest
    const long n = static_cast<long>(s.axes[a].values.size());
    p.values[a] = &s.axes[a].values[static_cast<size_t>(g % n)];
    g /= n;
  }
  return p;
}

config::Scenario point_scenario(const Spec& s, const Point& p) {
  std::vector<std::string> more;
  for (size_t a = 0; a < s.axes.size(); ++a)
    for (std::string& o : assignments(s.axes[a], *p.values[a])) more.push_back(std::move(o));
  return scenario_with(s, more);
}

std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

}  // namespace teleop::tools::sweep
