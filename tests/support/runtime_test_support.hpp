#pragma once
// What the tests that run the three programs over loopback DDS share: the loopback DDS
// configuration, CSV and JSON readers, and a fixture that starts the programs on a domain
// of their own with one --start-at.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "process_support.hpp"
#include "test_support.hpp"

namespace teleop::testing {

using nlohmann::json;

inline const std::string kSource = TELEOP_SOURCE_DIR;
inline const std::string kBin = TELEOP_BIN_DIR;
inline const std::string kPaper = kSource + "/config/paper.json";
inline const std::string kConst100 = R"({"type":"constant","value":0.1})";

// Whether the programs were built with the Fast DDS transport (TELEOP_WITH_FASTDDS).
#ifdef TELEOP_HAVE_FASTDDS
inline constexpr bool kHaveFastDds = true;
#else
inline constexpr bool kHaveFastDds = false;
#endif

// Tests parameterised by the vendor of all three programs (issue 12): the values and the
// ctest names (.../CycloneDds, .../FastDds). A case on Fast DDS skips in a build without it.
inline const auto kVendors = ::testing::Values("cyclonedds", "fastdds");
inline std::string vendor_name(const ::testing::TestParamInfo<const char*>& i) {
  return std::string(i.param) == "fastdds" ? "FastDds" : "CycloneDds";
}

// --transport of each program in RuntimeTest::run_three (all cyclonedds by default).
struct Transports {
  std::string leader = "cyclonedds", channel = "cyclonedds", follower = "cyclonedds";
  bool any_fastdds() const {
    return leader == "fastdds" || channel == "fastdds" || follower == "fastdds";
  }
};

class LoopbackEnv : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string uri = "file://" + kSource + "/config/dds/loopback.xml";
    ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);
    // --transport fastdds: the project's loopback profile, never Fast DDS's defaults.
    const std::string fast = kSource + "/config/dds/fastdds-loopback.xml";
    ASSERT_EQ(setenv("TELEOP_FASTDDS_PROFILES", fast.c_str(), 1), 0);
    ASSERT_EQ(unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE"), 0);
  }
};
inline const auto* const kLoopbackEnv = ::testing::AddGlobalTestEnvironment(new LoopbackEnv);

// Columns of a CSV by name.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int col(const std::string& n) const {
    for (size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return static_cast<int>(i);
    ADD_FAILURE() << "no column " << n;
    return 0;
  }
  double at(size_t row, const std::string& n) const {
    return rows[row][static_cast<size_t>(col(n))];
  }
};

inline Csv read_csv(const std::string& path) {
  Csv c;
  std::istringstream in(read_file(path));
  std::string line;
  if (!std::getline(in, line)) return c;
  std::stringstream h(line);
  for (std::string f; std::getline(h, f, ',');) c.names.push_back(f);
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ls(line);
    for (std::string f; std::getline(ls, f, ',');) r.push_back(std::strtod(f.c_str(), nullptr));
    c.rows.push_back(r);
  }
  return c;
}

inline json read_json(const std::string& path) {
  const std::string s = read_file(path);
  if (s.empty()) {
    ADD_FAILURE() << path << " missing or empty";
    return json::object();
  }
  return json::parse(s);
}

// One distributed run: the three programs on a domain of its own, with one --start-at.
class RuntimeTest : public ::testing::Test {
 protected:
  // ctest runs each case as its own process, one at a time (RUN_SERIAL): the pid gives a
  // domain no other case of this binary uses at the same moment. 20..99: the transport
  // unit test uses 100..199.
  int domain = 20 + static_cast<int>(getpid() % 80);
  TempDir tmp;
  std::string out = tmp.path().string();
  std::int64_t start_at = 0;

  std::vector<std::string> common(const std::string& outdir, double duration,
                                  const std::vector<std::string>& sets) {
    std::vector<std::string> a{"--config",   kPaper,
                               "--domain",   std::to_string(domain),
                               "--start-at", std::to_string(start_at),
                               "--duration", std::to_string(duration),
                               "--out",      outdir,
                               "--quiet"};
    for (const std::string& s : sets) {
      a.push_back("--set");
      a.push_back(s);
    }
    return a;
  }
  Process start(const std::string& program, const std::string& outdir, double duration,
                const std::vector<std::string>& sets, const std::vector<std::string>& extra = {},
                const std::string& log_name = "") {
    std::vector<std::string> argv{kBin + "/" + program};
    for (const std::string& s : common(outdir, duration, sets)) argv.push_back(s);
    for (const std::string& s : extra) argv.push_back(s);
    std::filesystem::create_directories(outdir);
    return Process(argv, outdir + "/" + (log_name.empty() ? program : log_name) + ".log");
  }
  // Starts leader, follower and channel for `duration` s, waits for the three.
  // With tr, each program on its own transport; the start margin stays 1.5 s, which must cover
  // the slower cross-vendor discovery too (about 1 s, docs/transport.md).
  void run_three(double duration, const std::vector<std::string>& sets, const std::string& dir,
                 const Transports& tr = {}) {
    start_at = realtime_now_ns() + 1'500'000'000;
    Process c = start("teleop-channel", dir, duration, sets, {"--transport", tr.channel});
    Process l = start("teleop-leader", dir, duration, sets, {"--transport", tr.leader});
    Process f = start("teleop-follower", dir, duration, sets, {"--transport", tr.follower});
    const double wait = duration + 20.0;
    EXPECT_EQ(l.wait(wait), 0) << l.log();
    EXPECT_EQ(f.wait(wait), 0) << f.log();
    EXPECT_EQ(c.wait(wait), 0) << c.log();
  }
};


/// The largest change of any of columns prefix_1..prefix_n from one row to the next, over
/// rows [from, to) (e.g. "tauf_" for the follower's torque steps per tick).
inline double max_step(const Csv& c, const std::string& prefix, int n, size_t from = 1,
                       size_t to = static_cast<size_t>(-1)) {
  double m = 0.0;
  to = std::min(to, c.rows.size());
  for (size_t k = std::max<size_t>(from, 1); k < to; ++k)
    for (int i = 1; i <= n; ++i)
      m = std::max(m, std::fabs(c.at(k, prefix + std::to_string(i)) -
                                c.at(k - 1, prefix + std::to_string(i))));
  return m;
}

/// The run time (s) of the first row whose `mode` column is m at or after time t_from; -1 if none.
inline double first_time_in_mode(const Csv& c, double m, double t_from = 0.0) {
  for (size_t k = 0; k < c.rows.size(); ++k)
    if (c.at(k, "t") >= t_from && c.at(k, "mode") == m) return c.at(k, "t");
  return -1.0;
}

}  // namespace teleop::testing
