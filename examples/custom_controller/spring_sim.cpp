// The linking route on teleop::core: register the types into the process's registry, then
// use the library as teleop sim does.
//   spring_sim CONFIG [K=V]...   (K=V as teleop's --set)
#include <cstdio>
#include <exception>
#include <string>
#include <teleop/config/scenario.hpp>
#include <teleop/sim/simulation.hpp>
#include <vector>

#include "custom_types.hpp"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: spring_sim CONFIG [K=V]...\n");
    return 2;
  }
  custom::register_types(teleop::config::Registry::global());
  try {
    const std::vector<std::string> sets(argv + 2, argv + argc);
    const teleop::config::Scenario s = teleop::config::load_scenario(argv[1], sets);
    const teleop::sim::SimulationResult r = teleop::config::make_simulation(s, "spring").run(false);
    std::printf("spring: rms_tracking_error %.6f rad over %ld ticks\n",
                r.metrics.rms_tracking_error, r.ticks);
    return r.diverged ? 1 : 0;
  } catch (const teleop::config::ConfigError& e) {
    std::fprintf(stderr, "spring_sim: %s\n", e.what());
    return 2;
  }
}
