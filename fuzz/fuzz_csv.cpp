// libFuzzer target: the CSV readers (issue 10): delay traces and replay references
// (util::read_numeric_csv underneath) and the run logs read back by `teleop run` and
// `teleop report` (io::read_csv_table). The input is written to a file, as the
// readers take paths; its first byte picks the replay reference's joint count. Fails on
// anything but the readers' documented errors and on accepted rows that break the
// readers' promises (finite values, strictly increasing times, delays >= 0).

#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "teleop/delay/trace_delay.hpp"
#include "teleop/env/operator_model.hpp"
#include "teleop/io/run_logs.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_csv: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int dof = 1 + data[0] % 3;
  static const std::string file = "/dev/shm/teleop_fuzz_csv_" + std::to_string(::getpid()) + ".csv";
  std::FILE* f = std::fopen(file.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 1 && std::fwrite(data + 1, 1, size - 1, f) != size - 1) std::abort();
  std::fclose(f);

  try {
    const teleop::delay::TraceRows rows = teleop::delay::read_trace_csv(file);
    require(rows.times.size() >= 2 && rows.times.size() == rows.delays.size(), "trace rows");
    for (std::size_t i = 0; i < rows.times.size(); ++i) {
      require(std::isfinite(rows.times[i]) && std::isfinite(rows.delays[i]), "finite trace");
      require(rows.delays[i] >= 0.0, "trace delay >= 0");
      require(i == 0 || rows.times[i] > rows.times[i - 1], "trace times increase");
    }
  } catch (const std::runtime_error&) {
  }
  try {
    const auto ref = teleop::env::ReplayReference::from_csv(file, dof);
    require(ref->dof() == dof, "replay dof");
    double q[3];
    ref->eval(0.5, q);
    for (int i = 0; i < dof; ++i) require(std::isfinite(q[i]), "finite replay value");
  } catch (const std::runtime_error&) {
  }
  try {
    const teleop::io::CsvTable t = teleop::io::read_csv_table(file);
    require(t.header.empty() || t.values.size() % t.header.size() == 0, "whole rows");
  } catch (const teleop::io::RunLogError&) {
  }
  return 0;
}
