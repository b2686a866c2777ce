// `teleop run`'s plan: folders, files and command lines of a run (run_plan.hpp).
#include "run_plan.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "teleop/transport/transport_factory.hpp"

namespace teleop::tools {

namespace fs = std::filesystem;

namespace {

const std::string kDevicePrefix = "device-";  // the roles of teleop-device: device-<side>

std::string g17(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The arguments every program gets, in the order teleop run has always passed them.
std::vector<std::string> common_args(const RunOptions& o, const config::Scenario& s,
                                     const RunContext& ctx) {
  std::vector<std::string> common{"--config", o.config};
  // The programs load the same plugins (absolute: they may run elsewhere than here).
  for (const std::string& p : o.plugins)
    common.insert(common.end(), {"--plugin", fs::absolute(p).lexically_normal().string()});
  for (const std::string& kv : scenario_overrides(o)) {
    if (kv.rfind("duration=", 0) == 0) continue;  // passed as --duration
    common.insert(common.end(), {"--set", kv});
  }
  common.insert(common.end(),
                {"--domain", std::to_string(ctx.domain), "--start-at",
                 std::to_string(ctx.start_at_ns), "--duration", g17(s.duration), "--quiet"});
  if (!o.cpus.empty()) common.insert(common.end(), {"--cpus", o.cpus});
  if (o.rx_priority >= 0)
    common.insert(common.end(), {"--rx-priority", std::to_string(o.rx_priority)});
  if (!ctx.security_dir.empty()) common.insert(common.end(), {"--security", ctx.security_dir});
  return common;
}

// The transport of `role` (a device without its own: its endpoint's; else cyclonedds).
std::string transport_of(const RunContext& ctx, const std::string& role) {
  if (const auto t = ctx.transports.find(role); t != ctx.transports.end()) return t->second;
  if (role.rfind(kDevicePrefix, 0) == 0)
    return transport_of(ctx, role.substr(kDevicePrefix.size()));
  return transport::kCycloneDds;
}

ProcessSpec program(const std::string& role, std::uint32_t pair, const RunLayout& layout,
                    const RunContext& ctx, const std::vector<std::string>& common) {
  ProcessSpec p;
  p.role = role;
  p.pair = pair;
  p.program = ctx.bin / ("teleop-" + role);
  p.log = layout.log(role, static_cast<int>(pair));
  p.args = common;
  p.args.insert(p.args.end(), {"--transport", transport_of(ctx, role)});
  if (role == "channel") {
    p.args.insert(p.args.end(), {"--out", layout.out.string()});
    for (std::size_t q = 0; q < layout.pair_dirs.size(); ++q)
      p.args.insert(p.args.end(), {"--pair", std::to_string(q)});
  } else {
    p.args.insert(p.args.end(),
                  {"--out", layout.pair_dirs[pair].string(), "--pair", std::to_string(pair)});
  }
  return p;
}

// One side's teleop-device, for the endpoint's pair and folder.
ProcessSpec device(const std::string& side, std::uint32_t pair, const RunLayout& layout,
                   const RunContext& ctx, const std::vector<std::string>& common) {
  ProcessSpec p = program(kDevicePrefix + side, pair, layout, ctx, common);
  p.program = ctx.bin / "teleop-device";
  p.args.insert(p.args.end(), {"--role", side});
  return p;
}

// `teleop record` beside the programs (docs/recording.md): the channel's transport, since
// every program talks to the channel whatever the mix.
ProcessSpec recorder(const RunOptions& o, const config::Scenario& s, const RunLayout& layout,
                     const RunContext& ctx) {
  ProcessSpec p;
  p.role = "recorder";
  p.program = ctx.bin / "teleop";
  p.log = layout.out / "recorder.log";
  p.auxiliary = true;
  const auto t = ctx.transports.find("channel");
  p.args = {"record",
            "--domain",
            std::to_string(ctx.domain),
            "--transport",
            t == ctx.transports.end() ? transport::kCycloneDds : t->second,
            "--out",
            layout.recording().string(),
            "--ros-namespace",
            s.device.ros_namespace,
            "--rt-priority",
            std::to_string(o.recorder_priority)};
  for (std::size_t q = 0; q < layout.pair_dirs.size(); ++q)
    p.args.insert(p.args.end(), {"--pair", std::to_string(q)});
  if (!ctx.security_dir.empty()) p.args.insert(p.args.end(), {"--security", ctx.security_dir});
  return p;
}

}  // namespace

std::vector<std::string> scenario_overrides(const RunOptions& o) {
  std::vector<std::string> sets = o.sets;
  if (!o.controller.empty()) sets.push_back("controller.type=" + o.controller);
  if (o.duration > 0) sets.push_back("duration=" + g17(o.duration));
  for (const char* side : {"leader", "follower"})
    if (o.device == side || o.device == "both")
      sets.push_back(std::string("device.") + side + "=external");
  return sets;
}

fs::path RunLayout::log(const std::string& role, int pair) const {
  return out / (pair_dirs.size() > 1 && role != "channel"
                    ? role + "-" + std::to_string(pair) + ".log"
                    : role + ".log");
}

std::vector<fs::path> RunLayout::stale_files(const std::string& controller, bool record) const {
  std::vector<fs::path> v;
  for (const fs::path& d : pair_dirs)
    for (const char* f : {"leader.csv", "follower.csv", "leader.json", "follower.json",
                          "summary.json", "scenario.json", "leader-device.csv",
                          "follower-device.csv", "leader-device.json", "follower-device.json"})
      v.push_back(d / f);
  for (const char* f : {"channel.csv", "channel.json", "summary.json"}) v.push_back(out / f);
  for (const fs::path& d : pair_dirs) v.push_back(d / (controller + ".csv"));
  if (record) v.push_back(recording());
  return v;
}

std::vector<fs::path> RunLayout::scenario_files() const {
  std::vector<fs::path> v{out / "scenario.json"};
  if (pair_dirs.size() > 1)
    for (const fs::path& d : pair_dirs) v.push_back(d / "scenario.json");
  return v;
}

RunLayout run_layout(const RunOptions& o, const config::Scenario& s) {
  RunLayout l;
  l.out = o.out.empty() ? fs::path("out") / (s.name + "-run") : fs::path(o.out);
  for (int p = 0; p < o.pairs; ++p)
    l.pair_dirs.push_back(o.pairs > 1 ? l.out / ("pair-" + std::to_string(p)) : l.out);
  return l;
}

RunPlan make_run_plan(const RunOptions& o, const config::Scenario& s, const RunContext& ctx) {
  RunPlan plan;
  plan.scenario = s;
  plan.layout = run_layout(o, s);
  plan.context = ctx;
  const std::vector<std::string> common = common_args(o, s, ctx);
  if (o.record) plan.processes.push_back(recorder(o, s, plan.layout, ctx));
  plan.processes.push_back(program("channel", 0, plan.layout, ctx, common));
  for (int p = 0; p < o.pairs; ++p)
    for (const char* role : {"follower", "leader"}) {
      const auto pair = static_cast<std::uint32_t>(p);
      const bool external = s.device.external(
          std::string(role) == "leader" ? control::Role::kLeader : control::Role::kFollower);
      if (external) plan.processes.push_back(device(role, pair, plan.layout, ctx, common));
      plan.processes.push_back(program(role, pair, plan.layout, ctx, common));
      if (external)
        plan.processes.back().args.insert(plan.processes.back().args.end(),
                                          {"--device", "external"});
    }
  return plan;
}

// --transport of teleop run: "cyclonedds", "fastdds" (every program), or a comma-separated
// list of role=name for leader, channel and follower (a role not named: cyclonedds).
std::map<std::string, std::string> parse_transport_spec(const std::string& spec) {
  const std::vector<std::string> names = transport::transport_names();
  const auto known = [&](const std::string& n) {
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  std::map<std::string, std::string> m{{"leader", transport::kCycloneDds},
                                       {"channel", transport::kCycloneDds},
                                       {"follower", transport::kCycloneDds}};
  const auto is_role = [&](const std::string& r) {
    return m.count(r) > 0 || r == kDevicePrefix + "leader" || r == kDevicePrefix + "follower";
  };
  if (spec.find('=') == std::string::npos) {
    if (!known(spec))
      throw std::invalid_argument("expected cyclonedds, fastdds or role=name,...; got '" + spec +
                                  "'");
    for (auto& [role, t] : m) t = spec;
    return m;
  }
  std::map<std::string, bool> seen;
  std::size_t from = 0;
  while (from <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', from), spec.size());
    const std::string item = spec.substr(from, comma - from);
    const std::size_t eq = item.find('=');
    const std::string role = eq == std::string::npos ? item : item.substr(0, eq);
    const std::string name = eq == std::string::npos ? "" : item.substr(eq + 1);
    if (!is_role(role))
      throw std::invalid_argument("'" + item +
                                  "': the role must be leader, channel, follower, device-leader "
                                  "or device-follower");
    if (seen[role]) throw std::invalid_argument("'" + role + "' given twice");
    seen[role] = true;
    if (!known(name))
      throw std::invalid_argument("'" + item + "': expected " + role + "=cyclonedds or " + role +
                                  "=fastdds");
    m[role] = name;
    from = comma + 1;
  }
  return m;
}

}  // namespace teleop::tools
