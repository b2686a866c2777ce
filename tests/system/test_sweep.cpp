// `teleop sweep` (docs/sweep.md): the exact boundary found by a sweep, bad input, --resume,
// Ctrl-C, --shard and `teleop sweep merge`, and a sweep through GNU parallel.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::run_command;
using teleop::testing::run_teleop;
using teleop::testing::shell_quote;
using teleop::testing::TempDir;

const std::string kSource = TELEOP_SOURCE_DIR;
const std::string kTeleop = shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop");
constexpr double kPi = 3.14159265358979323846;

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

/// results.csv as rows of named cells.
std::vector<std::map<std::string, std::string>> table(const fs::path& csv) {
  std::stringstream ss(read(csv));
  std::string line;
  std::getline(ss, line);
  const std::vector<std::string> names = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(ss, line)) {
    const std::vector<std::string> cells = split(line);
    EXPECT_EQ(cells.size(), names.size()) << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < names.size() && i < cells.size(); ++i) row[names[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

/// The one-way critical delay of the one-joint loop, written out from docs/sweep.md:
/// ω_c = √(2 J k_b − B² − 2 k_d B)/J, φ = atan2((k_d + B) ω_c, k_b − J ω_c²) − atan2(k_d ω_c,
/// k_b), T_c = (π − φ)/ω_c.
double critical_delay(double J, double kd, double kb, double B) {
  const double w = std::sqrt(2 * J * kb - B * B - 2 * kd * B) / J;
  const double phi = std::atan2((kd + B) * w, kb - J * w * w) - std::atan2(kd * w, kb);
  return (kPi - phi) / w;
}

/// Per k_b, the sweep's T axis must go from stable to not stable once, with T_c (J = 1,
/// B = 1: config/exact_one_link.json) between the last stable and the first other value.
void expect_boundary_within_one_step(const fs::path& dir, double kd, double step) {
  std::map<double, std::vector<std::pair<double, bool>>> by_kb;
  for (auto& row : table(dir / "results.csv"))
    by_kb[std::stod(row["kb"])].emplace_back(std::stod(row["T"]), row["verdict"] == "stable");
  ASSERT_GE(by_kb.size(), 3u);
  for (auto& [kb, line] : by_kb) {
    const double tc = critical_delay(1.0, kd, kb, 1.0);
    double last_stable = -1, first_other = 1e9;
    int switches = 0;
    for (size_t i = 0; i < line.size(); ++i) {
      if (line[i].second) last_stable = line[i].first;
      if (!line[i].second) first_other = std::min(first_other, line[i].first);
      if (i > 0 && line[i].second != line[i - 1].second) ++switches;
    }
    EXPECT_EQ(switches, 1) << "kb " << kb << ": stable, then not, once";
    EXPECT_NEAR(first_other - last_stable, step, 1e-9) << "kb " << kb;
    EXPECT_LE(last_stable, tc + step) << "kb " << kb << " T_c " << tc;
    EXPECT_GE(first_other, tc - step) << "kb " << kb << " T_c " << tc;
  }
}

TEST(ExactBoundarySweep, PdFindsTheBoundaryWithinOneGridStep) {
  TempDir tmp;
  const auto r = run_teleop("sweep " + shell_quote(kSource + "/config/sweeps/exact_p_d.json") +
                            " --quiet --out " + shell_quote(tmp.path().string()));
  ASSERT_EQ(r.code, 0) << r.output;
  expect_boundary_within_one_step(tmp.path(), 0.0, 0.04);
  // The map: teleop report draws it with the exact boundary over the verdicts.
  const auto rep = run_teleop("report " + shell_quote(tmp.path().string()));
  ASSERT_EQ(rep.code, 0) << rep.output;
  EXPECT_GT(fs::file_size(tmp.path() / "sweep_map.png"), 10000u);
  EXPECT_GT(fs::file_size(tmp.path() / "sweep_map_rms.png"), 10000u);
  EXPECT_NE(read(tmp.path() / "sweep_report.gp").find("exact boundary (teleop check)"),
            std::string::npos);
  // The table's exact_round_trip is `teleop check`'s number: 2 T_c.
  for (auto& row : table(tmp.path() / "results.csv"))
    EXPECT_NEAR(std::stod(row["exact_round_trip"]),
                2 * critical_delay(1.0, 0.0, std::stod(row["kb"]), 1.0), 1e-6);
}

TEST(ExactBoundarySweep, PdWithVelocityCouplingFindsTheBoundaryWithinOneGridStep) {
  TempDir tmp;
  const auto r = run_teleop("sweep " + shell_quote(kSource + "/config/sweeps/exact_pd_d.json") +
                            " --quiet --out " + shell_quote(tmp.path().string()));
  ASSERT_EQ(r.code, 0) << r.output;
  expect_boundary_within_one_step(tmp.path(), 1.0, 0.02);
}

TEST(ExactBoundaryCheck, CheckPrintsTheExactBoundaryBesideTheorem1) {
  const auto r = run_teleop("check " + shell_quote(kSource + "/config/exact_one_link.json") +
                            " --controller p_d,afpd_d --set controller.kb=2");
  EXPECT_EQ(r.code, 1) << r.output;  // Theorem 1 gives no positive bound for these gains
  char expected[64];
  std::snprintf(expected, sizeof expected, "critical round trip %.6f s",
                2 * critical_delay(1.0, 0.0, 2.0, 1.0));
  EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("afpd_d      exact    no exact boundary known"), std::string::npos);
  const auto paper = run_teleop("check " + shell_quote(kSource + "/config/paper.json"));
  EXPECT_NE(paper.output.find("no exact boundary known for this scenario: more than one joint"),
            std::string::npos)
      << paper.output;
}

/// A small fast spec in `dir`: 2 controllers x 4 k_b x 5 T = 40 points of 3 s.
fs::path small_spec(const fs::path& dir, const std::string& extra = "") {
  const fs::path spec = dir / "small.json";
  write(spec, R"({"base": ")" + kSource + R"(/config/exact_one_link.json",
    "set": ["duration=3"], "controllers": ["p_d", "pd_d"],
    "axes": [{"name": "kb", "path": "controller.kb", "values": [1, 2, 4, 8]},
             {"name": "T", "paths": ["delay.forward.value", "delay.backward.value"],
              "range": {"from": 0, "to": 0.8, "steps": 5}}],
    "verdict": {"window": 1, "growth": 1.0})" +
                  extra + "}");
  return spec;
}

std::string sweep(const fs::path& spec, const fs::path& out, const std::string& more = "",
                  bool quiet = true) {
  return "sweep " + shell_quote(spec.string()) + (quiet ? " --quiet" : "") + " --out " +
         shell_quote(out.string()) + " " + more;
}

TEST(Sweep, WritesOneRowPerPointAndSweepJson) {
  TempDir tmp;
  const auto r = run_teleop(sweep(small_spec(tmp.path()), tmp.path() / "a", "--jobs 2"));
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = table(tmp.path() / "a/results.csv");
  ASSERT_EQ(rows.size(), 40u);
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].at("index"), std::to_string(i));
  EXPECT_EQ(rows[0].at("controller"), "p_d");
  EXPECT_EQ(rows[39].at("controller"), "pd_d");
  EXPECT_EQ(rows[0].at("verdict"), "stable");
  const std::string info = read(tmp.path() / "a/sweep.json");
  for (const char* key : {"\"spec_hash\"", "\"state\": \"complete\"", "\"points\": 40",
                          "\"teleop\": \"", "\"wall_s\"", "\"points_per_s\""})
    EXPECT_NE(info.find(key), std::string::npos) << key << "\n" << info;
  // One jobs count or another: the same table.
  ASSERT_EQ(run_teleop(sweep(small_spec(tmp.path()), tmp.path() / "b", "--jobs 1")).code, 0);
  EXPECT_EQ(read(tmp.path() / "a/results.csv"), read(tmp.path() / "b/results.csv"));
}

TEST(Sweep, BadInputExitsTwoNamingTheAxisAndTheValueBeforeAnyPoint) {
  TempDir tmp;
  auto bad = [&](const std::string& axes, const std::string& expected) {
    const fs::path spec = tmp.path() / "bad.json";
    write(spec,
          R"({"base": ")" + kSource + R"(/config/exact_one_link.json", "axes": [)" + axes + "]}");
    const auto r = run_teleop(sweep(spec, tmp.path() / "out"));
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(tmp.path() / "out/results.csv"));
  };
  bad(R"({"path": "controller.kbb", "values": [1]})", "axis controller.kbb: value 1:");
  bad(R"({"name": "gain", "path": "controller.kb", "values": [1, -3]})", "axis gain: value -3:");
  bad(R"({"path": "controller.kb", "range": {"from": 1, "to": 2, "steps": 1001}},
         {"path": "controller.B", "range": {"from": 1, "to": 2, "steps": 1000}})",
      "above the bound of 1000000");
  bad(R"({"path": "controller.kb", "range": {"from": 0, "to": 2, "steps": 3, "scale": "log"}})",
      "a log range needs from > 0");
  const auto dir = run_teleop(sweep(tmp.path(), tmp.path() / "out"));  // not a regular file
  EXPECT_EQ(dir.code, 2) << dir.output;
  EXPECT_EQ(run_teleop(sweep(small_spec(tmp.path()), tmp.path() / "o", "--shard 3/2")).code, 2);
}

TEST(Sweep, ResumeKeepsFinishedRowsAndDropsAPartialLine) {
  TempDir tmp;
  const fs::path spec = small_spec(tmp.path());
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "full")).code, 0);
  const std::string full = read(tmp.path() / "full/results.csv");
  // A killed run: the header, three rows out of order and half a line.
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "part")).code, 0);
  std::stringstream ss(full);
  std::vector<std::string> lines;
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  write(tmp.path() / "part/results.csv", lines[0] + "\n" + lines[7] + "\n" + lines[2] + "\n" +
                                             lines[30] + "\n" + lines[5].substr(0, 9));
  const auto again = run_teleop(sweep(spec, tmp.path() / "part"));
  EXPECT_EQ(again.code, 2) << "an existing table needs --resume: " << again.output;
  const auto r = run_teleop(sweep(spec, tmp.path() / "part", "--resume", false));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("3 point(s) kept, 1 partial line(s) dropped"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("37 to run"), std::string::npos) << r.output;
  EXPECT_EQ(read(tmp.path() / "part/results.csv"), full);
  // Another spec in that directory is refused.
  const auto other =
      run_teleop(sweep(small_spec(tmp.path(), R"(, "sampling": {"mode": "lhs", "samples": 7})"),
                       tmp.path() / "part", "--resume"));
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("holds another sweep"), std::string::npos) << other.output;
}

TEST(Sweep, CtrlCLeavesWholeRowsAndResumeCompletesTheTable) {
  TempDir tmp;
  const fs::path spec = small_spec(tmp.path());
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "full")).code, 0);
  // 40 points of 30 s: several seconds; SIGINT after the first rows.
  const std::string longer = " --jobs 1 ";
  const fs::path long_spec = tmp.path() / "long.json";
  std::string text = read(spec);
  text.replace(text.find("duration=3"), 10, "duration=30");
  write(long_spec, text);
  const fs::path out = tmp.path() / "cut";
  const auto r =
      run_command(kTeleop + " " + sweep(long_spec, out, longer) + " & pid=$!; while [ ! -s " +
                  shell_quote((out / "results.csv").string()) + " ] || [ $(wc -l < " +
                  shell_quote((out / "results.csv").string()) +
                  ") -lt 3 ]; do sleep 0.05; done; kill -INT $pid; wait $pid");
  EXPECT_EQ(r.code, 130) << r.output;
  const std::string part = read(out / "results.csv");
  ASSERT_FALSE(part.empty());
  EXPECT_EQ(part.back(), '\n');
  const auto rows = table(out / "results.csv");
  EXPECT_GE(rows.size(), 2u);
  EXPECT_LT(rows.size(), 40u);
  EXPECT_NE(read(out / "sweep.json").find("\"state\": \"interrupted\""), std::string::npos);
  const auto again = run_teleop(sweep(long_spec, out, "--resume"));
  ASSERT_EQ(again.code, 0) << again.output;
  ASSERT_EQ(run_teleop(sweep(long_spec, tmp.path() / "one")).code, 0);
  EXPECT_EQ(read(out / "results.csv"), read(tmp.path() / "one/results.csv"));
}

TEST(Sweep, ShardsMergeIntoTheSingleProcessTable) {
  TempDir tmp;
  const fs::path spec = small_spec(tmp.path());
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "one")).code, 0);
  std::string dirs;
  for (int k = 1; k <= 3; ++k) {
    const fs::path d = tmp.path() / ("s" + std::to_string(k));
    ASSERT_EQ(run_teleop(sweep(spec, d, "--shard " + std::to_string(k) + "/3")).code, 0);
    EXPECT_EQ(table(d / "results.csv").size(), k == 1 ? 14u : 13u);
    dirs += " " + shell_quote(d.string());
  }
  const auto m = run_teleop("sweep merge --out " + shell_quote((tmp.path() / "m").string()) + dirs);
  ASSERT_EQ(m.code, 0) << m.output;
  EXPECT_EQ(read(tmp.path() / "m/results.csv"), read(tmp.path() / "one/results.csv"));
  // A shard missing: its points are named.
  const auto missing = run_teleop("sweep merge --out " + shell_quote((tmp.path() / "x").string()) +
                                  " " + shell_quote((tmp.path() / "s1").string()) + " " +
                                  shell_quote((tmp.path() / "s2").string()));
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("missing 13 of 40 points (index 2, 5, 8,"), std::string::npos)
      << missing.output;
  // A shard of another spec.
  const fs::path other =
      small_spec(tmp.path() / "s1", R"(, "sampling": {"mode": "random", "samples": 3})");
  ASSERT_EQ(run_teleop(sweep(other, tmp.path() / "r", "--shard 3/3")).code, 0);
  const auto mixed = run_teleop("sweep merge --out " + shell_quote((tmp.path() / "y").string()) +
                                dirs + " " + shell_quote((tmp.path() / "r").string()));
  EXPECT_EQ(mixed.code, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("from another spec"), std::string::npos) << mixed.output;
}

TEST(Sweep, GnuParallelShardsMatchTheSingleProcessTable) {
  // GNU parallel (Debian package `parallel`, scripts/lib.sh TELEOP_TEST_PACKAGES).
  ASSERT_EQ(run_command("parallel --version").code, 0) << "GNU parallel is not installed";
  TempDir tmp;
  const fs::path spec = small_spec(tmp.path());
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "one")).code, 0);
  const std::string shards = shell_quote((tmp.path() / "shard").string());
  const auto p = run_command("parallel --halt now,fail=1 -j 2 " + kTeleop + " sweep " +
                             shell_quote(spec.string()) + " --quiet --jobs 1 --shard {}/4 --out " +
                             shards + "{} ::: 1 2 3 4");
  ASSERT_EQ(p.code, 0) << p.output;
  const auto m = run_teleop("sweep merge --out " + shell_quote((tmp.path() / "m").string()) + " " +
                            shards + "1 " + shards + "2 " + shards + "3 " + shards + "4");
  ASSERT_EQ(m.code, 0) << m.output;
  EXPECT_EQ(read(tmp.path() / "m/results.csv"), read(tmp.path() / "one/results.csv"));
}

TEST(Sweep, ValuesBadOnlyTogetherAreInvalidRowsAndOneAxisDrawsLines) {
  // Each mean and amplitude is valid alone with the base's other value; together mean <
  // |amplitude| is not: that point is a row with the verdict "invalid", the others run.
  TempDir tmp;
  const fs::path spec = tmp.path() / "sines.json";
  write(spec, R"({"base": ")" + kSource + R"(/config/exact_one_link.json",
    "set": ["duration=2", "delay.forward={\"type\": \"sines\", \"mean\": 0.3, \"terms\": [{\"amplitude\": 0.1, \"omega\": 1}]}"],
    "axes": [{"name": "amp", "path": "delay.forward.terms.0.amplitude", "values": [0.1, 0.25]},
             {"name": "mean", "path": "delay.forward.mean", "values": [0.2, 0.3]}],
    "verdict": {"window": 0.5}})");
  const auto r = run_teleop(sweep(spec, tmp.path() / "out"));
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = table(tmp.path() / "out/results.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[2].at("verdict"), "invalid");  // amp 0.25, mean 0.2
  EXPECT_NE(rows[2].at("reason").find("delay.forward.mean"), std::string::npos);
  for (size_t i : {0u, 1u, 3u}) EXPECT_EQ(rows[i].at("verdict"), "stable") << i;
  // One axis: teleop report draws sweep_lines.png.
  const fs::path one = tmp.path() / "one.json";
  write(one, R"({"base": ")" + kSource + R"(/config/exact_one_link.json", "set": ["duration=2"],
    "controllers": "all", "axes": [{"path": "controller.kb", "values": [1, 2, 4]}],
    "verdict": {"window": 0.5}})");
  ASSERT_EQ(run_teleop(sweep(one, tmp.path() / "lines")).code, 0);
  const auto rep = run_teleop("report " + shell_quote((tmp.path() / "lines").string()));
  ASSERT_EQ(rep.code, 0) << rep.output;
  EXPECT_GT(fs::file_size(tmp.path() / "lines/sweep_lines.png"), 10000u);
  EXPECT_EQ(table(tmp.path() / "lines/results.csv").size(), 21u);  // "all": the seven built-ins
}

TEST(Sweep, RandomAndLatinHypercubeSamplesFollowTheSeed) {
  TempDir tmp;
  const std::string lhs = R"(, "sampling": {"mode": "lhs", "samples": 10, "seed": 7})";
  const fs::path spec = small_spec(tmp.path(), lhs);
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "a")).code, 0);
  ASSERT_EQ(run_teleop(sweep(spec, tmp.path() / "b")).code, 0);
  EXPECT_EQ(read(tmp.path() / "a/results.csv"), read(tmp.path() / "b/results.csv"));
  // Latin hypercube: each tenth of the T range [0, 0.8] holds one sample per controller.
  std::map<int, int> strata;
  for (auto& row : table(tmp.path() / "a/results.csv"))
    if (row["controller"] == "p_d") ++strata[static_cast<int>(std::stod(row["T"]) / 0.08)];
  EXPECT_EQ(strata.size(), 10u);
}

}  // namespace
