// The offending value in a configuration error is shown in full (issue 22 item 8;
// docs/config.md, "Validation and errors"): util::number_text is the shortest text that reads
// back as the same double, so 100.0000001 outside [0, 100] reads "got 100.0000001", where a
// stream's default 6 digits printed "got 100".
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/util/number_text.hpp"

namespace {

using teleop::util::number_text;

TEST(NumberText, ShortestTextThatReadsBack) {
  EXPECT_EQ(number_text(100.0000001), "100.0000001");
  EXPECT_EQ(number_text(100.0), "100");
  EXPECT_EQ(number_text(0.1), "0.1");
  EXPECT_EQ(number_text(1e300), "1e+300");
  EXPECT_EQ(number_text(1e-6), "1e-06");
  EXPECT_EQ(number_text(-2.5), "-2.5");
  EXPECT_EQ(number_text(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(number_text(-std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(number_text(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(number_text(std::numeric_limits<double>::denorm_min()), "5e-324");
  // Every finite double reads back exactly (random bit patterns over the whole range).
  std::mt19937_64 rng(22);
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t bits = rng();
    double v;
    std::memcpy(&v, &bits, sizeof v);
    if (!std::isfinite(v)) continue;
    ASSERT_EQ(std::strtod(number_text(v).c_str(), nullptr), v) << number_text(v);
  }
}

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

/// The error of loading the paper scenario with `sets`, without the file in front.
std::string error_of(const std::vector<std::string>& sets) {
  try {
    (void)teleop::config::load_scenario(kPaper, sets);
  } catch (const teleop::config::ConfigError& e) {
    const std::string what = e.what();
    return what.rfind(kPaper + ": ", 0) == 0 ? what.substr(kPaper.size() + 2) : what;
  }
  return "(no error)";
}

TEST(ConfigErrorValues, OffendingValueInFull) {
  EXPECT_EQ(error_of({"gravity=100.0000001"}),
            "gravity: expected a number in [0, 100], got 100.0000001");
  EXPECT_EQ(error_of({"leader.q0=[-100.00000000000001, 0]"}),
            "leader.q0[0]: expected a number in [-100, 100], got -100.00000000000001");
  // A relation between two values: both in full.
  EXPECT_EQ(
      error_of({"delay.forward={\"type\":\"sines\",\"mean\":0.1,\"terms\":[{\"amplitude\":"
                "0.1000001,\"omega\":1}]}"}),
      "delay.forward.mean: expected mean >= sum of |amplitude| (a delay is never negative), got "
      "mean 0.1 and sum 0.1000001");
}

}  // namespace
