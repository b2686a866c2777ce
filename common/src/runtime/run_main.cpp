#include "run_main.hpp"

#include <exception>
#include <iostream>
#include <sstream>

#include "teleop/util/error.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::runtime {
namespace {

// Each line of what (an error naming several faults has one a line) as "<name>: <line>".
void print_error(const std::string& name, const std::string& what) {
  std::istringstream lines(what);
  std::string line;
  while (std::getline(lines, line)) std::cerr << name << ": " << line << "\n";
  if (what.empty()) std::cerr << name << ": \n";
}

}  // namespace

std::string command_name(const CLI::App& app) {
  std::string name = app.get_name();
  const CLI::App* at = &app;
  for (;;) {
    const std::vector<CLI::App*> parsed = at->get_subcommands();
    if (parsed.empty()) return name;
    at = parsed.front();
    name += " " + at->get_name();
  }
}

int run_main(const std::string& program, int argc, char** argv, const std::string& description,
             const Setup& setup) {
  CLI::App app(description, program);
  try {
    const Action action = setup(app);
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      // --help and --help-all are ParseErrors too, with exit code 0.
      return app.exit(e) == 0 ? kExitOk : kExitUsage;
    }
    return action();
  } catch (const Error& e) {
    print_error(command_name(app), e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    print_error(command_name(app), e.what());
    return kExitFailure;
  }
}

}  // namespace teleop::runtime
