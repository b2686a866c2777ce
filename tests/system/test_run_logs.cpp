// `teleop run`'s log merge (io/run_logs.hpp): a batch run of the paper scenario split
// into the leader's and the follower's logs, as the two programs write them, must merge
// back into the very CSV `teleop sim` writes, with the metrics sim::MetricsAccumulator
// gives on the same numbers; shorter and cut-off logs use the common prefix; bad files give
// errors that name the file and what is wrong.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/io/run_logs.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/sim/simulation.hpp"
#include "test_support.hpp"

namespace {

using namespace teleop;
using io::RunLogError;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";
constexpr double kDuration = 1.2;  // s: 1201 ticks, settle tick 600

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// One side's log table: column names and a function giving the value of column c in row k.
struct SideTable {
  std::vector<std::string> names;
  std::vector<std::function<double(size_t)>> values;  // per column, of the row index
  void add(const std::string& name, std::function<double(size_t)> f) {
    names.push_back(name);
    values.push_back(std::move(f));
  }
  std::string csv(size_t rows, const std::function<bool(size_t)>& keep = nullptr) const {
    std::string s;
    for (size_t c = 0; c < names.size(); ++c) s += (c ? "," : "") + names[c];
    s += '\n';
    for (size_t r = 0; r < rows; ++r) {
      if (keep && !keep(r)) continue;
      for (size_t c = 0; c < names.size(); ++c) {
        if (c) s += ',';
        sim::append_number(s, values[c](r));
      }
      s += '\n';
    }
    return s;
  }
};

// The leader.csv / follower.csv columns, filled from a batch run's log, as the
// programs would have logged the same ticks. mode: 0 for the first 3 ticks, then 1.
SideTable leader_table(const sim::TrajectoryLog& log) {
  const sim::Columns& c = log.columns();
  SideTable t;
  auto col = [&](int i) { return [&log, i](size_t r) { return log.row(r)[i]; }; };
  t.add("t", col(c.t));
  const std::vector<std::pair<const char*, int>> groups = {
      {"ql", c.ql}, {"dql", c.dql}, {"qf_rx", c.qf_rx}, {"taul", c.taul}, {"xil", c.xil}};
  for (const auto& [stem, first] : groups)
    for (int i = 0; i < c.dof; ++i)
      t.add(std::string(stem) + "_" + std::to_string(i + 1), col(first + i));
  t.add("fe_rx", col(c.fe_meas));
  t.add("d_bwd", col(c.d_bwd));
  t.add("mode", [](size_t r) { return r < 3 ? 0.0 : 1.0; });
  t.add("coupling", [](size_t) { return 1.0; });
  t.add("rx_seq", [](size_t r) { return static_cast<double>(r) - 100.0; });
  t.add("wake_late_us", [](size_t r) { return 3.0 + static_cast<double>(r % 7); });
  return t;
}

SideTable follower_table(const sim::TrajectoryLog& log) {
  const sim::Columns& c = log.columns();
  SideTable t;
  auto col = [&](int i) { return [&log, i](size_t r) { return log.row(r)[i]; }; };
  t.add("t", col(c.t));
  const std::vector<std::pair<const char*, int>> groups = {
      {"qf", c.qf}, {"dqf", c.dqf}, {"ql_rx", c.ql_rx}, {"tauf", c.tauf}, {"xif", c.xif}};
  for (const auto& [stem, first] : groups)
    for (int i = 0; i < c.dof; ++i)
      t.add(std::string(stem) + "_" + std::to_string(i + 1), col(first + i));
  t.add("fe", col(c.fe));
  t.add("fe_meas", col(c.fe_meas));
  t.add("d_fwd", col(c.d_fwd));
  t.add("e_follower", col(c.e_follower));
  t.add("e_leader", col(c.e_leader));
  t.add("mode", [](size_t r) { return r < 3 ? 0.0 : r < 10 ? 2.0 : 1.0; });
  t.add("coupling", [](size_t) { return 1.0; });
  t.add("rx_seq", [](size_t r) { return static_cast<double>(r) - 100.0; });
  t.add("wake_late_us", [](size_t) { return 12.5; });
  return t;
}

// MetricsAccumulator fed from a `teleop sim`-layout CSV as written (10 digits), rows (ticks)
// 0..rows-1 for which keep(k): what the merge must reproduce.
sim::Metrics metrics_of_csv(const std::string& path, size_t rows, double duration, double h,
                            const std::function<bool(size_t)>& keep = nullptr) {
  const io::CsvTable tab = io::read_csv_table(path);
  const int n = (static_cast<int>(tab.columns()) - 7) / 10;
  const sim::Columns c(n);
  EXPECT_EQ(tab.header, c.names);
  sim::MetricsAccumulator acc(sim::MetricsAccumulator::settle_tick(duration, h));
  Eigen::VectorXd ql(n), qf(n), qlrx(n);
  for (size_t k = 0; k < rows && k < tab.rows(); ++k) {
    if (keep && !keep(k)) continue;
    const double* r = tab.row(k);
    for (int i = 0; i < n; ++i) {
      ql[i] = r[c.ql + i];
      qf[i] = r[c.qf + i];
      qlrx[i] = r[c.ql_rx + i];
    }
    acc.add(static_cast<long>(k), (ql - qf).norm(), (qlrx - qf).norm(), r[c.e_follower],
            r[c.e_leader], r[c.fe]);
  }
  return acc.result();
}

void expect_metrics_eq(const sim::Metrics& a, const sim::Metrics& b) {
  EXPECT_DOUBLE_EQ(a.rms_tracking_error, b.rms_tracking_error);
  EXPECT_DOUBLE_EQ(a.rms_delayed_tracking_error, b.rms_delayed_tracking_error);
  EXPECT_DOUBLE_EQ(a.max_abs_energy_error, b.max_abs_energy_error);
  EXPECT_DOUBLE_EQ(a.final_energy_error, b.final_energy_error);
  EXPECT_DOUBLE_EQ(a.rms_energy_error, b.rms_energy_error);
  EXPECT_DOUBLE_EQ(a.final_follower_energy, b.final_follower_energy);
  EXPECT_DOUBLE_EQ(a.final_leader_energy, b.final_leader_energy);
  EXPECT_DOUBLE_EQ(a.max_contact_force, b.max_contact_force);
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const RunLogError& e) {
    return e.what();
  }
  return "(no RunLogError)";
}

class RunLogs : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char buf[48];
    std::snprintf(buf, sizeof buf, "duration=%.17g", kDuration);
    scenario_ = new config::Scenario(config::load_scenario(kPaper, {buf}));
    result_ = new sim::SimulationResult(config::make_simulation(*scenario_, "afpd_d").run(true));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete scenario_;
  }
  void SetUp() override {
    ASSERT_FALSE(dir_.path().empty());
    leader_ = (dir_.path() / "leader.csv").string();
    follower_ = (dir_.path() / "follower.csv").string();
    sim_csv_ = (dir_.path() / "sim.csv").string();
    result_->log->write_csv(sim_csv_);
    rows_ = result_->log->rows();
  }
  void write_logs(size_t leader_rows, size_t follower_rows) {
    spit(leader_, leader_table(*result_->log).csv(leader_rows));
    spit(follower_, follower_table(*result_->log).csv(follower_rows));
  }
  io::MergedLogs merge() const {
    return io::merge_run_logs(leader_, follower_, scenario_->dof(), scenario_->control_period,
                              scenario_->duration);
  }

  static config::Scenario* scenario_;
  static sim::SimulationResult* result_;
  teleop::testing::TempDir dir_;
  std::string leader_, follower_, sim_csv_;
  size_t rows_ = 0;
};
config::Scenario* RunLogs::scenario_ = nullptr;
sim::SimulationResult* RunLogs::result_ = nullptr;

TEST_F(RunLogs, MergedCsvIsTheSimCsvAndMetricsMatch) {
  ASSERT_EQ(rows_, static_cast<size_t>(scenario_->ticks()) + 1);
  write_logs(rows_, rows_);
  const io::MergedLogs m = merge();
  EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  EXPECT_EQ(m.leader_rows, rows_);
  EXPECT_EQ(m.follower_rows, rows_);
  ASSERT_EQ(m.log.rows(), rows_);
  EXPECT_EQ(m.log.columns().names, sim::Columns(scenario_->dof()).names);

  // Byte for byte what `teleop sim` writes for the same ticks.
  const std::string merged = (dir_.path() / "afpd_d.csv").string();
  m.log.write_csv(merged);
  EXPECT_EQ(slurp(merged), slurp(sim_csv_));

  // The accumulator on the logged numbers, and (up to the 10-digit rounding of the logs)
  // the batch run's own metrics.
  expect_metrics_eq(m.metrics,
                    metrics_of_csv(sim_csv_, rows_, kDuration, scenario_->control_period));
  const sim::Metrics& ref = result_->metrics;
  EXPECT_NEAR(m.metrics.rms_tracking_error, ref.rms_tracking_error,
              1e-8 * ref.rms_tracking_error + 1e-12);
  EXPECT_NEAR(m.metrics.max_abs_energy_error, ref.max_abs_energy_error,
              1e-8 * ref.max_abs_energy_error + 1e-12);
  EXPECT_NEAR(m.metrics.max_contact_force, ref.max_contact_force,
              1e-8 * ref.max_contact_force + 1e-12);
  EXPECT_GT(m.metrics.rms_tracking_error, 0.0);  // the test has something to compare

  EXPECT_EQ(m.leader_modes[0], 3);
  EXPECT_EQ(m.leader_modes[1], static_cast<long>(rows_) - 3);
  EXPECT_EQ(m.follower_modes[2], 7);
}

TEST_F(RunLogs, ColumnOrderAndExtraColumnsDoNotMatter) {
  SideTable f = follower_table(*result_->log);
  std::reverse(f.names.begin(), f.names.end());
  std::reverse(f.values.begin(), f.values.end());
  f.add("something_new", [](size_t) { return 42.0; });
  spit(leader_, leader_table(*result_->log).csv(rows_));
  spit(follower_, f.csv(rows_));
  const std::string merged = (dir_.path() / "m.csv").string();
  merge().log.write_csv(merged);
  EXPECT_EQ(slurp(merged), slurp(sim_csv_));
}

TEST_F(RunLogs, ShorterFileGivesTheCommonPrefix) {
  for (const bool leader_short : {true, false}) {
    SCOPED_TRACE(leader_short ? "leader shorter" : "follower shorter");
    write_logs(leader_short ? 700 : rows_, leader_short ? rows_ : 700);
    const io::MergedLogs m = merge();
    ASSERT_EQ(m.log.rows(), 700u);
    ASSERT_EQ(m.warnings.size(), 1u);
    EXPECT_NE(m.warnings[0].find(leader_short ? leader_ : follower_), std::string::npos)
        << m.warnings[0];
    EXPECT_NE(m.warnings[0].find("ends at tick 699 (700 rows)"), std::string::npos)
        << m.warnings[0];
    expect_metrics_eq(m.metrics,
                      metrics_of_csv(sim_csv_, 700, kDuration, scenario_->control_period));

    // The summary marks the run interrupted at the last common tick, like `teleop sim`.
    const io::ControllerSummary c = io::run_controller_summary(*scenario_, "afpd_d", m, 1.5);
    EXPECT_TRUE(c.interrupted);
    EXPECT_EQ(c.ticks, 699);
    const nlohmann::json j = io::run_summary_json(*scenario_, c, nlohmann::json::object());
    EXPECT_TRUE(j.value("interrupted", false));
    EXPECT_DOUBLE_EQ(j["controllers"]["afpd_d"]["interrupted_at"].get<double>(),
                     699 * scenario_->control_period);
  }
}

TEST_F(RunLogs, RowsBeyondTheDurationAreIgnored) {
  write_logs(rows_, rows_);
  const io::MergedLogs m =
      io::merge_run_logs(leader_, follower_, scenario_->dof(), scenario_->control_period, 0.5);
  EXPECT_EQ(m.log.rows(), 501u);
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("using ticks up to 500"), std::string::npos) << m.warnings[0];
  EXPECT_EQ(m.last_tick, 500);
}

// Rows are joined on the tick t / h: a side that started late (after --start-at) or lost a
// row contributes only the ticks it has, with the tick numbers (settling) unchanged.
TEST_F(RunLogs, LateStartAndLostRowsKeepTheTickNumbers) {
  spit(leader_, leader_table(*result_->log).csv(rows_, [](size_t k) { return k >= 5; }));
  spit(follower_,
       follower_table(*result_->log).csv(rows_, [](size_t k) { return k != 100 && k != 650; }));
  const io::MergedLogs m = merge();
  const auto keep = [](size_t k) { return k >= 5 && k != 100 && k != 650; };
  EXPECT_EQ(m.first_tick, 5);
  EXPECT_EQ(m.last_tick, static_cast<long>(rows_) - 1);
  ASSERT_EQ(m.log.rows(), rows_ - 7);
  EXPECT_DOUBLE_EQ(m.log.row(0)[m.log.columns().t], 5 * scenario_->control_period);
  ASSERT_EQ(m.warnings.size(), 2u);
  EXPECT_NE(m.warnings[0].find(leader_ + " starts at tick 5"), std::string::npos) << m.warnings[0];
  EXPECT_NE(m.warnings[1].find(follower_ + " has no row for 2 tick(s)"), std::string::npos)
      << m.warnings[1];
  EXPECT_NE(m.warnings[1].find("the first: tick 100"), std::string::npos) << m.warnings[1];
  expect_metrics_eq(m.metrics,
                    metrics_of_csv(sim_csv_, rows_, kDuration, scenario_->control_period, keep));
  const io::ControllerSummary c = io::run_controller_summary(*scenario_, "afpd_d", m, 1.0);
  EXPECT_FALSE(c.interrupted);
}

TEST_F(RunLogs, CutOffLastLineIsDropped) {
  write_logs(rows_, rows_);
  std::string text = slurp(follower_);
  // A stop in the middle of writing row 1000: no final newline, a number cut short.
  const size_t row1000 = [&] {
    size_t p = 0;
    for (int i = 0; i < 1001; ++i) p = text.find('\n', p) + 1;
    return p;
  }();
  spit(follower_, text.substr(0, row1000 + 25));
  const io::MergedLogs m = merge();
  EXPECT_EQ(m.follower_rows, 1000u);
  EXPECT_EQ(m.log.rows(), 1000u);
  ASSERT_EQ(m.warnings.size(), 2u);
  EXPECT_NE(m.warnings[0].find("incomplete last line"), std::string::npos) << m.warnings[0];

  // Complete field count but no newline: still cut short (the last number may be partial).
  text = slurp(leader_);
  text.pop_back();
  spit(leader_, text);
  EXPECT_TRUE(io::read_csv_table(leader_).dropped_partial_line);
  EXPECT_EQ(io::read_csv_table(leader_).rows(), rows_ - 1);
}

TEST_F(RunLogs, BadFilesGiveClearErrors) {
  write_logs(rows_, rows_);
  const std::string missing = (dir_.path() / "nope.csv").string();
  std::string e = error_of([&] { io::merge_run_logs(missing, follower_, 2, 0.001, kDuration); });
  EXPECT_NE(e.find(missing), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;

  // A header without a needed column names the file and the column.
  SideTable f = follower_table(*result_->log);
  ASSERT_EQ(f.names[f.names.size() - 5], "e_leader");
  f.names[f.names.size() - 5] = "e_leaderX";
  spit(follower_, f.csv(rows_));
  e = error_of([&] { merge(); });
  EXPECT_NE(e.find(follower_), std::string::npos) << e;
  EXPECT_NE(e.find("lacks column(s) e_leader"), std::string::npos) << e;

  // The joint count must be the scenario's.
  write_logs(rows_, rows_);
  e = error_of(
      [&] { io::merge_run_logs(leader_, follower_, 3, scenario_->control_period, kDuration); });
  EXPECT_NE(e.find("2 joint(s)"), std::string::npos) << e;
  EXPECT_NE(e.find("the scenario has 3"), std::string::npos) << e;

  // A broken line before the end is an error with its line number, not silently dropped.
  std::string text = slurp(leader_);
  size_t p = 0;
  for (int i = 0; i < 10; ++i) p = text.find('\n', p) + 1;  // start of line 11
  text.insert(p, "1,oops,");
  spit(leader_, text);
  e = error_of([&] { merge(); });
  EXPECT_NE(e.find(leader_ + ": line 11"), std::string::npos) << e;

  // t must be on the tick grid and increase.
  SideTable l = leader_table(*result_->log);
  l.values[0] = [](size_t r) { return 0.0015 * static_cast<double>(r); };
  spit(leader_, l.csv(rows_));
  e = error_of([&] { merge(); });
  EXPECT_NE(e.find(leader_ + ": line 3: t = 0.0015 s is not a tick"), std::string::npos) << e;
  l.values[0] = [](size_t r) { return r == 7 ? 0.003 : 0.001 * static_cast<double>(r); };
  spit(leader_, l.csv(rows_));
  e = error_of([&] { merge(); });
  EXPECT_NE(e.find(leader_ + ": line 9: t = 0.003 s does not increase"), std::string::npos) << e;
  // No tick in common.
  spit(leader_, leader_table(*result_->log).csv(rows_, [](size_t k) { return k < 10; }));
  spit(follower_, follower_table(*result_->log).csv(rows_, [](size_t k) { return k >= 10; }));
  e = error_of([&] { merge(); });
  EXPECT_NE(e.find("no tick in common"), std::string::npos) << e;

  // Empty file, header only, numbers where the header should be.
  spit(leader_, "");
  EXPECT_NE(error_of([&] { merge(); }).find("empty"), std::string::npos);
  spit(leader_, leader_table(*result_->log).csv(0));
  EXPECT_NE(error_of([&] { merge(); }).find(leader_ + ": no data rows"), std::string::npos);
  spit(leader_, "0,1,2\n0,1,2\n");
  EXPECT_NE(error_of([&] { merge(); }).find("header line is missing"), std::string::npos);
}

TEST(RunLogsRuntime, CopiesTheProgramsCountersIntoRuntime) {
  teleop::testing::TempDir dir;
  const auto p = [&](const char* f) { return (dir.path() / f).string(); };
  const nlohmann::json endpoint = {
      {"role", "leader"},
      {"pair", 0},
      {"controller", "afpd_d"},
      {"ticks", 8000},
      {"interrupted", false},
      {"period_jitter_us", {{"p50", 4.5}, {"p99", 40.0}, {"p999", 120.0}, {"max", 300.0}}},
      {"overruns", 1},
      {"rejected", {{"total", 2}, {"nan", 2}}},
      {"safe_hold_entries", 0},
      {"samples_received", 7900},
      {"lost", 12},
      {"duplicate_peer_episodes", 0},
      {"fault", "none"},
      {"something_else", "x"}};
  const nlohmann::json dirstats = {
      {"received", 8001},
      {"forwarded", 8001},
      {"dropped", 0},
      {"duplicated", 0},
      {"out_of_bounds", 0},
      {"upstream_lost", 4},
      {"release_error_us", {{"p50", 20.0}, {"p99", 90.0}, {"max", 150.0}}},
      {"queue", 3}};
  io::write_json(p("leader.json"), endpoint);
  nlohmann::json follower = endpoint;
  follower["role"] = "follower";
  follower.erase("overruns");
  follower["period_jitter_us"].erase("p999");
  io::write_json(p("follower.json"), follower);
  io::write_json(p("channel.json"),
                 {{"role", "channel"}, {"forward", dirstats}, {"backward", dirstats}});

  std::vector<std::string> warnings;
  nlohmann::json rt =
      io::runtime_summary_json(p("leader.json"), p("follower.json"), p("channel.json"), warnings);
  EXPECT_EQ(rt["leader"]["period_jitter_us"], endpoint["period_jitter_us"]);
  EXPECT_EQ(rt["leader"]["rejected"], endpoint["rejected"]);
  EXPECT_EQ(rt["leader"]["samples_received"], 7900);
  EXPECT_FALSE(rt["leader"].contains("something_else"));
  EXPECT_EQ(rt["leader"]["lost"], 12);
  EXPECT_EQ(rt["leader"]["fault"], "none");
  EXPECT_EQ(rt["channel"]["forward"]["upstream_lost"], 4);
  EXPECT_EQ(rt["leader"].size(), 8u);
  EXPECT_FALSE(rt["follower"].contains("overruns"));
  EXPECT_FALSE(rt["follower"]["period_jitter_us"].contains("p999"));
  EXPECT_EQ(rt["channel"]["forward"]["release_error_us"], dirstats["release_error_us"]);
  EXPECT_FALSE(rt["channel"]["backward"].contains("queue"));
  EXPECT_EQ(rt["channel"]["backward"]["forwarded"], 8001);
  ASSERT_EQ(warnings.size(), 2u);
  std::string all;
  for (const auto& w : warnings) {
    EXPECT_NE(w.find(p("follower.json")), std::string::npos) << w;
    all += w + "\n";
  }
  EXPECT_NE(all.find("no key \"overruns\""), std::string::npos) << all;
  EXPECT_NE(all.find("no key \"p999\""), std::string::npos) << all;

  // Several pairs through one channel: that pair's counters from "per_pair".
  nlohmann::json pair1 = dirstats;
  pair1["received"] = 77;
  io::write_json(p("channel.json"),
                 {{"role", "channel"},
                  {"forward", dirstats},
                  {"backward", dirstats},
                  {"per_pair", {{"1", {{"forward", pair1}, {"backward", pair1}}}}}});
  warnings.clear();
  rt = io::runtime_summary_json(p("leader.json"), p("follower.json"), p("channel.json"), warnings,
                                1);
  EXPECT_EQ(rt["channel"]["forward"]["received"], 77);
  EXPECT_EQ(warnings.size(), 2u);  // the follower's two, as above
  warnings.clear();
  rt = io::runtime_summary_json(p("leader.json"), p("follower.json"), p("channel.json"), warnings,
                                3);
  EXPECT_EQ(rt["channel"]["forward"]["received"], 8001);  // totals, with a warning
  ASSERT_EQ(warnings.size(), 3u);
  EXPECT_NE(warnings[2].find("using the totals"), std::string::npos) << warnings[2];

  // Missing and broken files: warnings, no exception, the rest still there.
  spit(p("follower.json"), "{ not json");
  std::filesystem::remove(p("channel.json"));
  warnings.clear();
  rt = io::runtime_summary_json(p("leader.json"), p("follower.json"), p("channel.json"), warnings);
  EXPECT_EQ(rt["leader"]["overruns"], 1);
  EXPECT_TRUE(rt["follower"].empty());
  EXPECT_TRUE(rt["channel"].empty());
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("not valid JSON"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[1].find(p("channel.json") + ": missing"), std::string::npos) << warnings[1];
}

// A run that ends before t_settle (a killed peer, Ctrl-C) has no tracking error: the
// summary says null and why, never 0 (issue 10).
TEST_F(RunLogs, RunEndingBeforeSettleHasNullTrackingError) {
  write_logs(500, 500);  // ticks 0..499; the settle tick is 600
  const io::MergedLogs m = merge();
  EXPECT_FALSE(m.metrics.has_tracking_error());
  EXPECT_EQ(m.metrics.settle_tick, 600);
  const io::ControllerSummary c = io::run_controller_summary(*scenario_, "afpd_d", m, 1.0);
  const nlohmann::json j = io::run_summary_json(*scenario_, c, nlohmann::json::object());
  const nlohmann::json& a = j["controllers"]["afpd_d"];
  EXPECT_TRUE(a["rms_tracking_error"].is_null()) << a.dump();
  EXPECT_TRUE(a["rms_delayed_tracking_error"].is_null()) << a.dump();
  EXPECT_NE(a.value("rms_unavailable", "").find("ended before t_settle (tick 600)"),
            std::string::npos)
      << a.dump();
  EXPECT_TRUE(a["max_abs_energy_error"].is_number());  // the other metrics are still there
  // One tick past the settle tick is enough for a number.
  write_logs(602, 602);
  const io::MergedLogs m2 = merge();
  EXPECT_TRUE(m2.metrics.has_tracking_error());
  EXPECT_EQ(m2.metrics.settled_ticks, 2);
  EXPECT_TRUE(io::metrics_json(m2.metrics)["rms_tracking_error"].is_number());
  EXPECT_FALSE(io::metrics_json(m2.metrics).contains("rms_unavailable"));
}

TEST_F(RunLogs, SummaryHasTheSimSchemaPlusRuntime) {
  write_logs(rows_, rows_);
  const io::MergedLogs m = merge();
  io::ControllerSummary c = io::run_controller_summary(*scenario_, "afpd_d", m, 2.5);
  EXPECT_FALSE(c.interrupted);
  // write_run_results adds the endpoints' saturation counts from their <role>.json.
  c.saturation = result_->saturation;
  const nlohmann::json rt = {{"leader", nlohmann::json::object()}};
  const nlohmann::json run = io::run_summary_json(*scenario_, c, rt);
  const nlohmann::json batch = io::summary_json(*scenario_, {*result_});
  EXPECT_EQ(run["runtime"], rt);
  // Same keys everywhere as `teleop sim`'s summary, same stability verdicts.
  nlohmann::json a = run;
  a.erase("runtime");
  const nlohmann::json fa = a.flatten(), fb = batch.flatten();
  EXPECT_EQ(fa.size(), fb.size());
  for (const auto& item : fb.items()) EXPECT_TRUE(fa.contains(item.key())) << item.key();
  EXPECT_EQ(run["stability"], batch["stability"]);
  EXPECT_EQ(run["controllers"]["afpd_d"]["wall_time_s"], 2.5);
  EXPECT_EQ(run["scenario"], batch["scenario"]);
  EXPECT_EQ(run["duration"], batch["duration"]);
}

// `teleop merge DIR` (deploy/netns/run.sh uses it): the same files as `teleop run` writes,
// from the logs and DIR/scenario.json, with the same numbers as merge_run_logs.
TEST_F(RunLogs, TeleopMergeWritesWhatTeleopRunWrites) {
  write_logs(rows_, rows_);
  io::write_json((dir_.path() / "scenario.json").string(), scenario_->json);
  const std::string teleop = teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop");
  const std::string dir = teleop::testing::shell_quote(dir_.path().string());
  auto r = teleop::testing::run_command(teleop + " merge " + dir);
  ASSERT_EQ(r.code, 0) << r.output;
  const io::MergedLogs m = merge();
  std::ifstream in(dir_.path() / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["controllers"]["afpd_d"]["rms_tracking_error"].get<double>(),
            m.metrics.rms_tracking_error);
  EXPECT_EQ(j["controllers"]["afpd_d"]["max_abs_energy_error"].get<double>(),
            m.metrics.max_abs_energy_error);
  EXPECT_TRUE(j.contains("runtime"));
  EXPECT_EQ(slurp((dir_.path() / "afpd_d.csv").string()), slurp(sim_csv_));
  // No channel.json here: a warning, not a failure; no follower.csv: exit 1.
  EXPECT_NE(r.output.find("channel.json"), std::string::npos) << r.output;
  std::filesystem::remove(follower_);
  r = teleop::testing::run_command(teleop + " merge " + dir);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("follower.csv"), std::string::npos) << r.output;
}

// The cut metrics of a distributed run (io::add_cut_metrics) are the batch simulator's:
// the same accumulator on the follower's tool point from the logged q, q̇ and the logged
// true force. Fed the batch run's own log of the Panda experiment (12 s: the press and the
// first ~60 mm of the line), they equal the batch run's metrics exactly, and the tool path is
// the one `teleop sim` writes.
TEST(RunLogsCut, CutMetricsOfTheMergedRowsAreTheSimulatorsOwn) {
  const config::Scenario s = config::load_scenario(
      std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json", {"duration=12"});
  sim::SimulationResult r = config::make_simulation(s, "pd_d").run(true);
  ASSERT_TRUE(r.cut && r.log);
  ASSERT_GT(r.cut->ticks_cutting, 100) << "the tool never cut: the test would prove nothing";
  io::MergedLogs m(s.dof());
  m.log = *r.log;
  io::add_cut_metrics(s, m);
  ASSERT_TRUE(m.cut);
  const sim::CutMetrics &a = *r.cut, &b = *m.cut;
  EXPECT_EQ(b.fraction_cut, a.fraction_cut);
  EXPECT_EQ(b.contact_losses, a.contact_losses);
  EXPECT_EQ(b.longest_gap, a.longest_gap);
  EXPECT_EQ(b.ticks_cutting, a.ticks_cutting);
  EXPECT_EQ(b.force_mean, a.force_mean);
  EXPECT_EQ(b.force_std, a.force_std);
  EXPECT_EQ(b.deviation_rms, a.deviation_rms);
  EXPECT_EQ(b.deviation_max, a.deviation_max);
  EXPECT_EQ(m.cut_path.values, r.cut_path.values);
  // In the summary under "cut", as teleop sim has it.
  const io::ControllerSummary c = io::run_controller_summary(s, "pd_d", m, 12.0);
  const nlohmann::json run = io::run_summary_json(s, c, nlohmann::json::object());
  EXPECT_EQ(run["controllers"]["pd_d"]["cut"],
            io::summary_json(s, {r})["controllers"]["pd_d"]["cut"]);
  // The scenario.json teleop run writes beside the logs loads from there (teleop merge DIR):
  // its URDF and replay CSV paths are absolute.
  teleop::testing::TempDir dir;
  io::write_json((dir.path() / "scenario.json").string(), s.json);
  const config::Scenario again = config::load_scenario((dir.path() / "scenario.json").string());
  EXPECT_EQ(again.dof(), 7);
  EXPECT_EQ(again.follower.robot.urdf.file, s.follower.robot.urdf.file);
  // Without a cutting task nothing is added.
  config::Scenario no_cut = s;
  no_cut.cut.reset();
  io::MergedLogs none(s.dof());
  none.log = *r.log;
  io::add_cut_metrics(no_cut, none);
  EXPECT_FALSE(none.cut);
}

}  // namespace

// `teleop run` end to end: the three real programs over loopback DDS for a short run, on a
// domain of its own (200..230, from the pid).
namespace {

std::string run_env() {
  return "CYCLONEDDS_URI=" +
         teleop::testing::shell_quote(std::string("file://") + TELEOP_SOURCE_DIR +
                                      "/config/dds/loopback.xml") +
         " ";
}

int test_domain(int offset) { return 200 + (static_cast<int>(getpid()) + offset) % 31; }

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

TEST(TeleopRun, ShortRunWritesTheSimOutputs) {
  teleop::testing::TempDir dir;
  const auto out = dir.path() / "run";
  const auto r = teleop::testing::run_command(
      run_env() + teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " run " +
      teleop::testing::shell_quote(kPaper) +
      " --controller pd_d --duration 1.5 --quiet --cpus 0 --domain " +
      std::to_string(test_domain(0)) + " --out " + teleop::testing::shell_quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.output;  // --cpus 0: all three programs on CPU 0
  for (const char* f : {"leader.log", "follower.log", "channel.log", "leader.csv", "follower.csv",
                        "pd_d.csv", "summary.json", "scenario.json"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  const io::CsvTable merged = io::read_csv_table((out / "pd_d.csv").string());
  EXPECT_EQ(merged.header, sim::Columns(2).names);
  EXPECT_EQ(merged.rows(), 1501u) << r.output;
  const nlohmann::json j = read_json(out / "summary.json");
  EXPECT_EQ(j["duration"], 1.5);
  ASSERT_TRUE(j["controllers"].contains("pd_d")) << j.dump(1);
  EXPECT_GT(j["controllers"]["pd_d"]["rms_tracking_error"].get<double>(), 0.0);
  EXPECT_TRUE(j["stability"].contains("pd_d"));
  for (const char* side : {"leader", "follower"}) {
    const nlohmann::json& s = j["runtime"][side];
    for (const char* k :
         {"period_jitter_us", "overruns", "rejected", "safe_hold_entries", "samples_received"})
      EXPECT_TRUE(s.contains(k)) << side << " " << k << "\n" << j.dump(1);
    EXPECT_GT(s["samples_received"].get<double>(), 0.0) << side;
  }
  for (const char* d : {"forward", "backward"})
    EXPECT_GT(j["runtime"]["channel"][d]["forwarded"].get<double>(), 0.0) << d;
  EXPECT_EQ(read_json(out / "scenario.json")["controller"]["type"], "pd_d");
  for (const char* f : {"leader.json", "follower.json", "channel.json"})
    EXPECT_EQ(read_json(out / f)["publish_failures"], 0) << f;
}

TEST(TeleopRun, BadCpuListIsExit2BeforeAnythingStarts) {
  teleop::testing::TempDir dir;
  const auto r = teleop::testing::run_command(
      run_env() + teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " run " +
      teleop::testing::shell_quote(kPaper) + " --cpus 1-0 --quiet --out " +
      teleop::testing::shell_quote((dir.path() / "run").string()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--cpus 1-0: expected a CPU list"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "run" / "leader.log"));
}

TEST(TeleopRun, SigtermStillWritesTheSummary) {
  teleop::testing::TempDir dir;
  const auto out = dir.path() / "run";
  // The run would last 30 s; SIGTERM arrives at about t = 2 s (t = 0 is 2 s after launch).
  const auto r = teleop::testing::run_command(
      run_env() + teleop::testing::shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " run " +
      teleop::testing::shell_quote(kPaper) + " --duration 30 --quiet --domain " +
      std::to_string(test_domain(7)) + " --out " + teleop::testing::shell_quote(out.string()) +
      " & pid=$!; sleep 4; kill -TERM $pid; wait $pid");
  EXPECT_EQ(r.code, 130) << r.output;
  const nlohmann::json j = read_json(out / "summary.json");
  EXPECT_TRUE(j.value("interrupted", false)) << j.dump(1);
  const double at = j["controllers"]["afpd_d"]["interrupted_at"].get<double>();
  EXPECT_GT(at, 0.0);
  EXPECT_LT(at, 29.0);
  // Every tick up to the stop is in the merged CSV.
  const double h = config::load_scenario(kPaper).control_period;
  const io::CsvTable merged = io::read_csv_table((out / "afpd_d.csv").string());
  ASSERT_GT(merged.rows(), 0u);
  const long first = std::lround(merged.row(0)[0] / h);
  EXPECT_EQ(static_cast<long>(merged.rows()), std::lround(at / h) - first + 1);
  EXPECT_FALSE(read_json(out / "leader.json")["ticks"].is_null());
}

}  // namespace
