#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "teleop/config/registry.hpp"

namespace teleop::tools {

void add_plugin_option(CLI::App& app, std::vector<std::string>& plugins) {
  app.add_option("--plugin", plugins,
                 "shared library adding controller or delay types, loaded before the "
                 "configuration is read (repeatable; docs/config.md, \"Plugins\")")
      ->type_name("PATH");
}

std::vector<std::string> controller_list(const std::string& spec, const std::string& fallback) {
  const config::Registry& registry = config::Registry::global();
  if (spec.empty()) return {fallback};
  if (spec == "all") return registry.controller_names();
  std::vector<std::string> out;
  std::stringstream ss(spec);
  std::string name;
  while (std::getline(ss, name, ',')) {
    if (!registry.controller(name))
      throw config::ConfigError(
          "--controller", "expected all or a comma-separated list of " +
                              config::Registry::quoted(registry.controller_names()) + "; got '" +
                              name + "'");
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  }
  return out;
}

void print_cut_table(const std::vector<std::pair<std::string, sim::CutMetrics>>& rows,
                     const config::Scenario& s) {
  if (rows.empty()) return;
  // The cutting task (docs/simulation.md §7): what Fig. 8 of the paper shows.
  std::printf("\n%-11s %8s %7s %10s %9s %9s %10s %10s\n", "controller", "cut_%", "losses", "gap_mm",
              "F_mean", "F_std", "dev_rms_mm", "dev_max_mm");
  for (const auto& [controller, c] : rows)
    std::printf("%-11s %8.2f %7d %10.2f %9.3f %9.3f %10.3f %10.3f\n", controller.c_str(),
                100.0 * c.fraction_cut, c.contact_losses, 1e3 * c.longest_gap, c.force_mean,
                c.force_std, 1e3 * c.deviation_rms, 1e3 * c.deviation_max);
  std::printf("cut: F_e above %.3g N on the line of %.3f m; losses: cutting stopped and resumed\n",
              s.cut ? s.cut->force_threshold : 0.0, rows.front().second.length);
}

CLI::Validator ros_namespace_validator(const std::string& name) {
  return CLI::Validator(
      [](const std::string& ns) {
        return config::valid_ros_namespace(ns)
                   ? std::string()
                   : std::string("expected ") + config::kRosNamespaceForm + ", got '" + ns + "'";
      },
      name);
}

void add_join_options(CLI::App& app, JoinOptions& o, const std::string& verb) {
  app.add_option("--domain", o.domain, "DDS domain id of the deployment")
      ->check(CLI::Range(0, 232));
  app.add_option("--transport", o.transport, "cyclonedds or fastdds")
      ->check(CLI::IsMember({"cyclonedds", "fastdds"}));
  app.add_option("--security", o.security, "DDS Security: the PKI directory (docs/security.md)");
  app.add_option("--identity", o.identity, "with --security: the identity to join as");
  app.add_option("--pair", o.pairs,
                 "a pair whose state topics to " + verb + " (repeatable; default 0)");
  app.add_option("--duration", o.duration,
                 "seconds to " + verb + " (default: until SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--ros-namespace", o.ros_namespace,
                 "the ROS 2 namespace of the device boundary's topics (device.namespace; "
                 "default /teleop)")
      ->check(ros_namespace_validator("NS"));
}

}  // namespace teleop::tools
