// libFuzzer target: the configuration reader (issue 10). The first input byte picks what
// the rest is: 0 a whole scenario file, 1 one `--set path=value` override of the paper
// scenario, 2 the content of an `@file` override (`--set delay.forward=@FILE`). Besides
// sanitizer findings it fails on anything but a ConfigError for a bad input (an uncaught
// exception terminates) and on an accepted scenario outside the bounds of
// common/include/teleop/config/limits.hpp (docs/config.md, "Ranges").

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "teleop/config/limits.hpp"
#include "teleop/config/scenario.hpp"

namespace {

namespace limits = teleop::config::limits;

std::string scratch_file(const char* role) {
  return "/dev/shm/teleop_fuzz_config_" + std::to_string(::getpid()) + "_" + role + ".json";
}

void write_file(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

void check_bounds(const teleop::config::Scenario& s) {
  bool ok = s.ticks() >= 1 && s.ticks() <= limits::kMaxTicks && s.dof() >= 1 &&
            s.dof() <= limits::kMaxJoints && s.physics_substeps <= limits::kMaxSubsteps &&
            s.control_period >= limits::kMinPeriod;
  for (const auto* d : {&s.forward, &s.backward})
    ok = ok && teleop::config::make_delay(*d)->upper_bound() <= limits::kMaxDelay;
  if (!ok) {
    std::fprintf(stderr, "fuzz_config: a scenario outside the bounds was accepted\n");
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::uint8_t mode = data[0] % 3;
  ++data;
  --size;
  static const std::string paper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";
  try {
    teleop::config::Scenario s;
    if (mode == 0) {
      const std::string file = scratch_file("scenario");
      write_file(file, data, size);
      s = teleop::config::load_scenario(file);
    } else if (mode == 1) {
      const std::string set(reinterpret_cast<const char*>(data), size);
      s = teleop::config::load_scenario(paper, {set});
    } else {
      const std::string file = scratch_file("profile");
      write_file(file, data, size);
      s = teleop::config::load_scenario(paper, {"delay.forward=@" + file});
    }
    check_bounds(s);
  } catch (const teleop::config::ConfigError&) {
    // the expected outcome of a bad input: exit 2 naming the field
  }
  return 0;
}
