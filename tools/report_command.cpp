#include <iostream>

#include "commands.hpp"

namespace teleop::tools {

Action add_report_command(CLI::App& app) {
  auto dir = std::make_shared<std::string>();
  app.add_option("dir", *dir, "run directory with summary.json and <controller>.csv")->required();
  return [dir] {
    std::cerr << "teleop report: not implemented yet\n";
    return 1;
  };
}

}  // namespace teleop::tools
