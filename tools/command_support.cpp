#include <algorithm>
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

bool load_plugins(const char* command, const std::vector<std::string>& plugins) {
  try {
    config::load_plugins(plugins);
  } catch (const std::runtime_error& e) {
    std::cerr << command << ": --plugin: " << e.what() << "\n";
    return false;
  }
  return true;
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

}  // namespace teleop::tools
