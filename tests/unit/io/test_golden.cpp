// The paper scenario against its reference results in tests/data (docs/simulation.md §6):
// summary metrics to 3e-11 relative (round-off; 1e-13 absolute near zero) and the
// every-100th-tick trajectories to 1e-8 absolute (the CSV's own rounding), five controllers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "teleop/config/scenario.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/sim/simulation.hpp"

namespace {

using namespace teleop;

struct GoldenCsv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

GoldenCsv read_csv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  GoldenCsv g;
  std::string line, cell;
  std::getline(in, line);
  std::stringstream hs(line);
  while (std::getline(hs, cell, ',')) g.header.push_back(cell);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::vector<double> row;
    while (std::getline(ls, cell, ',')) row.push_back(std::stod(cell));
    g.rows.push_back(row);
  }
  return g;
}

class Golden : public ::testing::TestWithParam<control::ControllerType> {
 protected:
  static void SetUpTestSuite() {
    scenario_ = new config::Scenario(
        config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json"));
    std::ifstream in(std::string(TELEOP_TEST_DATA) + "/paper_summary.json");
    summary_ = new nlohmann::json(nlohmann::json::parse(in));
  }
  static void TearDownTestSuite() {
    delete scenario_;
    delete summary_;
  }
  static config::Scenario* scenario_;
  static nlohmann::json* summary_;
};
config::Scenario* Golden::scenario_ = nullptr;
nlohmann::json* Golden::summary_ = nullptr;

TEST_P(Golden, MatchesReference) {
  const control::ControllerType type = GetParam();
  const std::string name = control::controller_type_name(type);
  sim::Simulation simulation =
      config::make_simulation(*scenario_, control::controller_type_name(type));
  const sim::SimulationResult r = simulation.run(true);
  ASSERT_EQ(r.ticks, 30000);
  ASSERT_TRUE(r.log.has_value());
  ASSERT_EQ(r.log->rows(), 30001u);

  // Summary metrics.
  const nlohmann::json got = io::metrics_json(r.metrics);
  const nlohmann::json& want = (*summary_)["controllers"][name];
  ASSERT_EQ(want.size(), 8u);
  double worst_rel = 0.0;
  for (auto it = want.begin(); it != want.end(); ++it) {
    ASSERT_TRUE(got.contains(it.key())) << it.key();
    const double w = it.value().get<double>(), g = got[it.key()].get<double>();
    // Round-off only: the worst seen on g++ 12 -O2 is 1.1e-11 relative (afpd_d).
    const double tol = std::max(3e-11 * std::fabs(w), 1e-13);
    EXPECT_NEAR(g, w, tol) << name << " " << it.key();
    if (std::fabs(w) > 1e-9) worst_rel = std::max(worst_rel, std::fabs(g - w) / std::fabs(w));
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", worst_rel);
  RecordProperty("worst_summary_rel_error", buf);
  // Stability report.
  for (const char* dir : {"forward", "backward"}) {
    const nlohmann::json& ws = (*summary_)["stability"][name][dir];
    const control::ChannelStability& c = std::string(dir) == "forward" ? r.forward : r.backward;
    EXPECT_NEAR(c.bound, ws["bound"].get<double>(), 1e-12) << name << " " << dir;
    EXPECT_NEAR(c.d_max, ws["d_max"].get<double>(), 1e-12);
    EXPECT_NEAR(c.ddot_max, ws["ddot_max"].get<double>(), 1e-12);
    EXPECT_EQ(c.satisfied, ws["satisfied"].get<bool>());
  }
  // Trajectories, every 100th tick.
  const GoldenCsv g = read_csv(std::string(TELEOP_TEST_DATA) + "/paper_" + name + "_every100.csv");
  ASSERT_EQ(g.rows.size(), 301u);
  const auto& names = r.log->columns().names;
  std::vector<int> index;
  for (const std::string& h : g.header) {
    const auto it = std::find(names.begin(), names.end(), h);
    ASSERT_NE(it, names.end()) << "column " << h;
    index.push_back(static_cast<int>(it - names.begin()));
  }
  double worst = 0.0;
  for (size_t i = 0; i < g.rows.size(); ++i) {
    const double* row = r.log->row(i * 100);
    for (size_t c = 0; c < index.size(); ++c) {
      const double err = std::fabs(row[index[c]] - g.rows[i][c]);
      worst = std::max(worst, err);
      // The golden CSV carries 9 significant digits: 5e-9 is its rounding.
      ASSERT_LE(err, 1e-8) << name << " tick " << i * 100 << " column " << g.header[c];
    }
  }
  std::snprintf(buf, sizeof buf, "%.3g", worst);
  RecordProperty("worst_abs_error", buf);
}

INSTANTIATE_TEST_SUITE_P(PaperScenario, Golden,
                         ::testing::ValuesIn(control::all_controller_types()),
                         [](const auto& info) {
                           return std::string(control::controller_type_name(info.param));
                         });

}  // namespace
