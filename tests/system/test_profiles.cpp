// WAN delay profiles (issue 4; docs/system.md, "The channel"; docs/config.md, "`delay`"): the
// `trace` and `ou` profiles, the presets in config/profiles/, and `teleop check` /
// `teleop sim` on each of them.
//
// - Every preset loads as delay.forward and delay.backward of config/paper.json, `teleop
//   check` runs on it (exit 0 or 1, never 2) and reports the release rule, and a 1 s
//   `teleop sim` with it stays finite.
// - trace: reproduces its CSV bit for bit at the row times, interpolates linearly
//   between them, holds or loops at the end; a steep segment between two ticks is found
//   by `teleop check`, and the channel's release falls back to FIFO (release_time).
// - ou: a pure function of (seed, t): the same for a seed whatever the evaluation order,
//   different for another seed, inside [min, max], with the configured mean, standard
//   deviation, increment variance and correlation time over a long horizon.
// - Bad trace and ou configurations exit 2 naming the field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/control/stability.hpp"
#include "teleop/delay/ou_delay.hpp"
#include "teleop/delay/release_time.hpp"
#include "teleop/delay/trace_delay.hpp"
#include "teleop/util/error.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using teleop::config::ConfigError;
using teleop::config::load_scenario;
using teleop::config::make_delay;
using teleop::delay::OuDelay;
using teleop::delay::OuParams;
using teleop::delay::TraceDelay;
using teleop::delay::TraceEnd;
using teleop::delay::TraceRows;
using teleop::testing::CommandResult;
using teleop::testing::run_teleop;
using teleop::testing::shell_quote;
using teleop::testing::TempDir;

const std::string kSource = TELEOP_SOURCE_DIR;
const std::string kPaper = kSource + "/config/paper.json";

std::string preset_path(const std::string& name) {
  return kSource + "/config/profiles/" + name + ".json";
}

json paper() {
  std::ifstream in(kPaper);
  return json::parse(in);
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

/// config/paper.json with both delays replaced, written to dir/name.
std::string write_scenario(const fs::path& dir, const json& forward, const json& backward,
                           const std::string& name = "scenario.json") {
  json j = paper();
  j["delay"]["forward"] = forward;
  j["delay"]["backward"] = backward;
  write_text(dir / name, j.dump(2));
  return (dir / name).string();
}

/// Every number in a summary.json's "controllers" section.
void expect_finite_metrics(const fs::path& summary) {
  std::ifstream in(summary);
  ASSERT_TRUE(in) << summary;
  const json j = json::parse(in);
  ASSERT_TRUE(j.contains("controllers")) << j.dump();
  int n = 0;
  for (const auto& c : j["controllers"].items()) {
    EXPECT_FALSE(c.value().contains("diverged_at")) << c.key();
    for (const auto& m : c.value().items()) {
      if (!m.value().is_number()) continue;
      EXPECT_TRUE(std::isfinite(m.value().get<double>())) << c.key() << "." << m.key();
      ++n;
    }
  }
  EXPECT_GE(n, 8) << j.dump();
}

// ---------------------------------------------------------------------------------------
// Presets

class Preset : public ::testing::TestWithParam<const char*> {
 protected:
  std::vector<std::string> both() const {
    return {"delay.forward=@" + preset_path(GetParam()),
            "delay.backward=@" + preset_path(GetParam()), "delay.backward.seed=2"};
  }
  std::string sets() const {
    std::string s;
    for (const std::string& o : both()) s += " --set " + shell_quote(o);
    return s;
  }
};

TEST_P(Preset, FileSaysWhereItsNumbersComeFrom) {
  std::ifstream in(preset_path(GetParam()));
  ASSERT_TRUE(in) << preset_path(GetParam());
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_NE(text.str().find("// Where the numbers come from"), std::string::npos);
  // A single profile object (with // comments), not a whole scenario.
  const json j = json::parse(text.str(), nullptr, true, /*ignore_comments=*/true);
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j.contains("type"));
  EXPECT_FALSE(j.contains("delay"));
}

TEST_P(Preset, LoadsAsBothDelaysOfThePaperScenario) {
  const auto s = load_scenario(kPaper, both());
  EXPECT_EQ(s.forward.type, s.backward.type);
  EXPECT_EQ(s.backward.seed, 2u);
  for (const auto* spec : {&s.forward, &s.backward}) {
    const auto d = make_delay(*spec);
    const double ub = d->upper_bound();
    ASSERT_TRUE(std::isfinite(ub) && ub > 0.0) << ub;
    for (double t = 0.0; t <= 30.0; t += 0.0137) {
      const double v = d->delay(t);
      ASSERT_TRUE(v >= 0.0 && v <= ub) << GetParam() << " d(" << t << ") = " << v;
      ASSERT_TRUE(std::isfinite(d->rate(t))) << t;
    }
  }
}

TEST_P(Preset, CheckRunsAndReportsTheReleaseRule) {
  const CommandResult r = run_teleop("check " + shell_quote(kPaper) + sets());
  EXPECT_TRUE(r.code == 0 || r.code == 1) << r.output;
  EXPECT_NE(r.output.find("bound 1.5510 s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("d_max"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("forward  |d'| < 1 holds"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("backward |d'| < 1 holds"), std::string::npos) << r.output;
  const bool all = r.output.find("all conditions hold") != std::string::npos;
  EXPECT_EQ(all, r.code == 0) << r.output;
}

TEST_P(Preset, ShortSimStaysFinite) {
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  const CommandResult r =
      run_teleop("sim " + shell_quote(kPaper) + sets() + " --duration 1 --quiet --out " +
                 shell_quote(dir.path().string()));
  ASSERT_EQ(r.code, 0) << r.output;
  expect_finite_metrics(dir.path() / "summary.json");
}

INSTANTIATE_TEST_SUITE_P(ConfigProfiles, Preset,
                         ::testing::Values("lan", "metro", "transatlantic", "geo-satellite", "lte",
                                           "paper"),
                         [](const auto& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

TEST(Presets, PaperPresetIsThePaperScenariosDelay) {
  const auto s = load_scenario(kPaper, {"delay.forward=@" + preset_path("paper")});
  const auto mine = make_delay(s.forward);
  const auto original = make_delay(load_scenario(kPaper).forward);
  for (double t = 0.0; t <= 30.0; t += 0.001) ASSERT_EQ(mine->delay(t), original->delay(t)) << t;
}

TEST(Presets, LteHasBurstyLossAndTheOthersKeepTheirLossModels) {
  const auto lte = load_scenario(kPaper, {"delay.forward=@" + preset_path("lte")});
  EXPECT_EQ(lte.forward.type, "ou");
  EXPECT_EQ(lte.forward.loss.model, "gilbert_elliott");
  EXPECT_GT(lte.forward.loss.p_good_to_bad, 0.0);
  EXPECT_LT(lte.forward.loss.p_bad_to_good, 1.0);
  EXPECT_GT(lte.forward.loss.loss_bad, lte.forward.loss.loss_good);
  EXPECT_EQ(
      load_scenario(kPaper, {"delay.forward=@" + preset_path("transatlantic")}).forward.loss.model,
      "bernoulli");
  EXPECT_EQ(load_scenario(kPaper, {"delay.forward=@" + preset_path("lan")}).forward.loss.model,
            "none");
}

// ---------------------------------------------------------------------------------------
// trace

const char* kTraceCsv =
    "t,delay\n"
    "# a comment line, and an empty line next\n"
    "\n"
    "0.0,0.1\n"
    "0.5,0.3\n"
    "1.25,0.2\n"
    "2.0,0.2\n"
    "3.1,0.15\n";
const std::vector<double> kTraceT = {0.0, 0.5, 1.25, 2.0, 3.1};
const std::vector<double> kTraceD = {0.1, 0.3, 0.2, 0.2, 0.15};

class TraceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(dir_.path().empty());
    csv_ = (dir_.path() / "trace.csv").string();
    write_text(csv_, kTraceCsv);
  }
  /// The profile as the scenario loader builds it, from a config in the same folder that
  /// names the CSV by a relative path.
  std::unique_ptr<teleop::delay::DelayProfile> load(const char* end) const {
    const json p = {{"type", "trace"}, {"file", "trace.csv"}, {"end", end}};
    const auto s = load_scenario(write_scenario(dir_.path(), p, p));
    EXPECT_EQ(s.forward.file, csv_);  // resolved against the config's folder
    return make_delay(s.forward);
  }
  TempDir dir_;
  std::string csv_;
};

TEST_F(TraceTest, ReadsTheCsvAsWritten) {
  const TraceRows rows = teleop::delay::read_trace_csv(csv_);
  EXPECT_EQ(rows.times, kTraceT);
  EXPECT_EQ(rows.delays, kTraceD);
}

TEST_F(TraceTest, ReproducesTheRowsExactlyAndInterpolatesLinearly) {
  for (const char* end : {"hold", "loop"}) {
    SCOPED_TRACE(end);
    const auto d = load(end);
    const size_t n = kTraceT.size();
    // Exactly at the rows (in loop mode the last row's time starts the next period).
    for (size_t i = 0; i + 1 < n; ++i) EXPECT_EQ(d->delay(kTraceT[i]), kTraceD[i]) << i;
    if (std::string(end) == "hold") {
      EXPECT_EQ(d->delay(kTraceT[n - 1]), kTraceD[n - 1]);
    }
    // Linear between them, with the segment's slope as the rate.
    for (size_t i = 0; i + 1 < n; ++i) {
      const double slope = (kTraceD[i + 1] - kTraceD[i]) / (kTraceT[i + 1] - kTraceT[i]);
      for (double w : {0.0, 0.1, 0.25, 0.5, 0.9}) {
        const double t = kTraceT[i] + w * (kTraceT[i + 1] - kTraceT[i]);
        EXPECT_NEAR(d->delay(t), kTraceD[i] + w * (kTraceD[i + 1] - kTraceD[i]), 1e-15) << t;
        EXPECT_NEAR(d->rate(t), slope, 1e-12) << t;
      }
    }
    EXPECT_EQ(d->upper_bound(), 0.3);
  }
}

TEST_F(TraceTest, HoldKeepsTheEndValues) {
  const auto d = load("hold");
  for (double t : {3.1, 3.5, 10.0, 1e6}) {
    EXPECT_EQ(d->delay(t), 0.15) << t;
    EXPECT_EQ(d->rate(t), 0.0) << t;
  }
  EXPECT_EQ(d->delay(-1.0), 0.1);
  EXPECT_EQ(d->rate(-1.0), 0.0);
}

TEST_F(TraceTest, LoopRepeatsWithThePeriodOfTheTrace) {
  const auto d = load("loop");
  const double period = 3.1;
  // Off the wrap points themselves: d jumps there, and t + m·P carries round-off.
  for (double t = 0.01; t < period - 0.01; t += 0.0373) {
    for (int m : {1, 2, 7}) {
      EXPECT_NEAR(d->delay(t + m * period), d->delay(t), 1e-12) << t << " + " << m << " P";
      EXPECT_NEAR(d->rate(t + m * period), d->rate(t), 1e-9) << t;
    }
  }
  // After the last row comes the first: d jumps from 0.15 back to 0.1 at each wrap.
  EXPECT_NEAR(d->delay(period - 1e-9), 0.15, 1e-9);
  EXPECT_EQ(d->delay(period), 0.1);
  EXPECT_NEAR(d->delay(period + 0.25), 0.2, 1e-12);  // halfway to (0.5, 0.3)
  const auto* pl = dynamic_cast<const teleop::delay::PiecewiseLinearDelay*>(d.get());
  ASSERT_NE(pl, nullptr);
  EXPECT_TRUE(std::isinf(pl->max_abs_rate(0.0, 10.0)));  // the jump
  EXPECT_FALSE(std::isinf(pl->max_abs_rate(0.0, 3.0)));  // before the first wrap
  EXPECT_DOUBLE_EQ(pl->max_abs_rate(0.0, 3.0), 0.4);     // (0.3 - 0.1) / 0.5
  EXPECT_DOUBLE_EQ(pl->max_delay(0.0, 10.0), 0.3);
  EXPECT_DOUBLE_EQ(pl->max_delay(1.5, 3.0), 0.2);
}

TEST_F(TraceTest, SimReceivesWhatTheTraceSays) {
  // teleop sim logs d_fwd at every tick: it is the trace, evaluated at t_k.
  const json p = {{"type", "trace"}, {"file", csv_}, {"end", "loop"}};
  const std::string cfg = write_scenario(dir_.path(), p, p);
  const fs::path out = dir_.path() / "out";
  const CommandResult r = run_teleop("sim " + shell_quote(cfg) + " --duration 4 --quiet --out " +
                                     shell_quote(out.string()));
  ASSERT_EQ(r.code, 0) << r.output;
  expect_finite_metrics(out / "summary.json");
  std::ifstream csv(out / "afpd_d.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  std::vector<std::string> head;
  for (std::stringstream ss(line); std::getline(ss, line, ',');) head.push_back(line);
  const auto col = std::find(head.begin(), head.end(), "d_fwd") - head.begin();
  ASSERT_LT(static_cast<size_t>(col), head.size());
  const auto d = load("loop");
  long rows = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    for (std::stringstream ss(line); std::getline(ss, line, ',');) v.push_back(std::stod(line));
    const double t = static_cast<double>(rows) * 1e-3;
    ASSERT_NEAR(v[static_cast<size_t>(col)], d->delay(t), 1e-9) << "t = " << t;
    ++rows;
  }
  EXPECT_EQ(rows, 4001);
}

// A rise of 10 ms within 0.6 ms that lies between the ticks 1.000 and 1.001 s: the
// samples at the ticks see slope 0, the exact check sees |ḋ| = 16.7 ≥ 1.
const char* kSteepCsv = "0,0.05\n1.0002,0.05\n1.0008,0.06\n5,0.06\n";

TEST_F(TraceTest, SteepSegmentBetweenTicksIsFoundAndReleaseFallsBackToFifo) {
  write_text(dir_.path() / "steep.csv", kSteepCsv);
  const json p = {{"type", "trace"}, {"file", "steep.csv"}};
  const auto s = load_scenario(write_scenario(dir_.path(), p, p));
  const auto d = make_delay(s.forward);
  const auto c = teleop::control::check_channel(*d, 1.551, 0.5, 4000, 1e-3);
  EXPECT_EQ(c.ddot_max, 0.0);  // sampled at the ticks: both neighbours are flat
  EXPECT_NEAR(c.ddot_sup, 0.01 / 0.0006, 1e-6);
  EXPECT_FALSE(c.rate_below_one);
  EXPECT_FALSE(c.satisfied);
  EXPECT_NE(c.reason.find("between ticks"), std::string::npos) << c.reason;

  // The channel's release rule (release_time.hpp): an arrival whose release would land
  // on the steep part cannot use r − d(r) = a and is released at a + d(a).
  const double a = 0.9505;  // a + d(a) = 1.0005, inside the rise
  const auto rel = teleop::delay::release_time(*d, a);
  EXPECT_FALSE(rel.converged);
  EXPECT_EQ(rel.time, a + d->delay(a));
  // Away from the rise the rule is exact.
  const auto ok = teleop::delay::release_time(*d, 2.0);
  EXPECT_TRUE(ok.converged);
  EXPECT_NEAR(ok.time - d->delay(ok.time), 2.0, 1e-12);

  const CommandResult r = run_teleop(
      "check " + shell_quote((dir_.path() / "scenario.json").string()) + " --set duration=4");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("forward  |d'| < 1 does not hold"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("falls back to FIFO release"), std::string::npos) << r.output;
}

TEST_F(TraceTest, TakesTheLossKeysLikeEveryProfile) {
  const json p = {
      {"type", "trace"},
      {"file", "trace.csv"},
      {"loss", {{"model", "gilbert_elliott"}, {"p_good_to_bad", 0.01}, {"p_bad_to_good", 0.2}}},
      {"duplicate", 0.05},
      {"seed", 9}};
  const auto s = load_scenario(write_scenario(dir_.path(), p, p));
  EXPECT_EQ(s.forward.loss.model, "gilbert_elliott");
  EXPECT_EQ(s.forward.loss.p_bad_to_good, 0.2);
  EXPECT_EQ(s.forward.duplicate, 0.05);
  EXPECT_EQ(s.forward.seed, 9u);
  EXPECT_EQ(s.forward.trace_end, TraceEnd::kHold);  // the default
}

// ---------------------------------------------------------------------------------------
// ou

OuParams ou_params(std::uint64_t seed) {
  OuParams p;
  p.mean = 0.05;
  p.sigma = 0.005;
  p.tau = 0.1;
  p.min = 0.0;
  p.max = 1.0;  // far away: no clamping
  p.dt = 1e-3;
  p.seed = seed;
  return p;
}

std::vector<double> probe_times(size_t n, double horizon, unsigned seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, horizon);
  std::vector<double> t(n);
  for (double& x : t) x = u(g);
  return t;
}

TEST(OuDelay, SameSeedSamePathWhateverTheEvaluationOrder) {
  const OuDelay a(ou_params(7)), b(ou_params(7));
  const std::vector<double> times = probe_times(5000, 100.0, 1);
  std::vector<double> forward(times.size());
  for (size_t i = 0; i < times.size(); ++i) forward[i] = a.delay(times[i]);
  // b: in reverse order, interleaved with far-away evaluations that evict its cache.
  for (size_t i = times.size(); i-- > 0;) {
    b.delay(times[i] * 37.0 + 11.0);
    ASSERT_EQ(b.delay(times[i]), forward[i]) << times[i];
  }
  // And a sorted sweep through the same object.
  std::vector<size_t> order(times.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t x, size_t y) { return times[x] < times[y]; });
  for (size_t i : order) ASSERT_EQ(a.delay(times[i]), forward[i]);
  // A clone is the same function too.
  const auto c = a.clone();
  for (size_t i = 0; i < 100; ++i) ASSERT_EQ(c->delay(times[i]), forward[i]);
}

TEST(OuDelay, AnotherSeedAnotherPath) {
  const OuDelay a(ou_params(7)), b(ou_params(8));
  int differ = 0;
  for (long k = 0; k < 2000; ++k) differ += a.grid_value(k * 10) != b.grid_value(k * 10);
  EXPECT_EQ(differ, 2000);
}

TEST(OuDelay, SeedComesFromTheProfilesSeedKey) {
  json p = {{"type", "ou"}, {"mean", 0.05}, {"sigma", 0.005}, {"tau", 0.1}, {"max", 0.2}};
  json q = p;
  q["seed"] = 5;
  TempDir dir;
  const auto s = load_scenario(write_scenario(dir.path(), p, q));
  EXPECT_EQ(s.forward.ou.seed, 1u);
  EXPECT_EQ(s.backward.ou.seed, 5u);
  EXPECT_EQ(s.forward.ou.dt, 1e-3);  // default grid
  EXPECT_EQ(s.forward.ou.min, 0.0);  // default lower clamp
  const auto f = make_delay(s.forward), b = make_delay(s.backward);
  EXPECT_NE(f->delay(1.2345), b->delay(1.2345));
  const auto again = make_delay(load_scenario(write_scenario(dir.path(), p, q, "b.json")).forward);
  for (double t = 0.0; t < 5.0; t += 0.0011) ASSERT_EQ(again->delay(t), f->delay(t));
}

TEST(OuDelay, StaysWithinItsBoundsAndReachesThem) {
  OuParams p = ou_params(3);
  p.min = p.mean - 0.5 * p.sigma;
  p.max = p.mean + 0.5 * p.sigma;
  const OuDelay d(p);
  EXPECT_EQ(d.upper_bound(), p.max);
  long at_min = 0, at_max = 0;
  for (const double t : probe_times(100000, 1000.0, 2)) {
    const double v = d.delay(t);
    ASSERT_GE(v, p.min) << t;
    ASSERT_LE(v, p.max) << t;
    at_min += v == p.min;
    at_max += v == p.max;
  }
  EXPECT_GT(at_min, 1000);  // clamping is active: about 30 % of the time at each bound
  EXPECT_GT(at_max, 1000);
  EXPECT_EQ(d.delay(-5.0), d.delay(0.0));
  EXPECT_EQ(d.delay(1e12), d.grid_value(std::numeric_limits<std::int64_t>::max()));
  EXPECT_GE(d.horizon(), 1e7);
}

TEST(OuDelay, LinearBetweenGridPointsWithTheSegmentSlopeAsRate) {
  const OuDelay d(ou_params(4));
  for (long k : {0L, 1L, 17L, 999L, 123456L, 98765432L}) {
    const double a = d.grid_value(k), b = d.grid_value(k + 1);
    const double t = static_cast<double>(k) * 1e-3;
    // t / dt carries round-off of ~1e-8 at k ~ 1e8: 1e-10 s of slack.
    EXPECT_NEAR(d.delay(t), a, 1e-10) << k;
    EXPECT_NEAR(d.delay(t + 0.25e-3), a + 0.25 * (b - a), 1e-10) << k;
    EXPECT_NEAR(d.rate(t + 0.5e-3), (b - a) / 1e-3, 1e-9) << k;
  }
}

TEST(OuDelay, HasTheConfiguredMeanStdAndCorrelationOverALongHorizon) {
  // 2000 s = 20 000 τ sampled every 10 ms (2e5 points). Standard errors: mean
  // σ sqrt(2τ/T) = 5e-5 s; std ~0.7 %; increment variance ~0.3 %; autocorrelation ~0.01.
  const OuParams p = ou_params(11);
  const OuDelay d(p);
  const long n = 200000, stride = 10, lag = 100;  // lag = τ / dt
  double sum = 0, sum2 = 0, inc2 = 0, cross = 0;
  for (long i = 0; i < n; ++i) {
    const long k = i * stride;
    const double x = d.grid_value(k) - p.mean;
    const double dx = d.grid_value(k + 1) - d.grid_value(k);
    const double y = d.grid_value(k + lag) - p.mean;
    sum += x;
    sum2 += x * x;
    inc2 += dx * dx;
    cross += x * y;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5 * 5e-5);
  EXPECT_NEAR(std::sqrt(var), p.sigma, 0.05 * p.sigma);
  // Var(x_{k+1} − x_k) = 2σ² (1 − e^{−dt/τ}): checks the finest bridge level.
  const double expected_inc = 2 * p.sigma * p.sigma * (1 - std::exp(-p.dt / p.tau));
  EXPECT_NEAR(inc2 / n / expected_inc, 1.0, 0.03);
  // corr(x_t, x_{t+τ}) = e^{−1}.
  EXPECT_NEAR(cross / n / var, std::exp(-1.0), 0.04);
}

TEST(OuDelay, CheckSeesEverySegmentOfTheGrid) {
  // Grid 0.4 ms, ticks 1 ms: most segments lie between ticks; the exact maximum is at
  // least the sampled one and matches a sweep over all segments.
  OuParams p = ou_params(5);
  p.dt = 4e-4;
  const OuDelay d(p);
  const auto c = teleop::control::check_channel(d, 1.551, 0.5, 2000, 1e-3);
  double sweep = 0.0;
  for (long k = 0; k <= 5000; ++k)  // up to the segment that starts at t = 2 s
    sweep = std::max(sweep, std::fabs(d.grid_value(k + 1) - d.grid_value(k)) / p.dt);
  EXPECT_DOUBLE_EQ(c.ddot_sup, sweep);
  EXPECT_GE(c.ddot_sup, c.ddot_max);
  EXPECT_EQ(c.rate_below_one, sweep < 1.0);
}

TEST(OuDelay, RejectsInconsistentParameters) {
  OuParams p = ou_params(1);
  p.tau = 0.0;
  EXPECT_THROW(OuDelay{p}, teleop::InputError);
  p = ou_params(1);
  p.max = p.mean / 2;
  EXPECT_THROW(OuDelay{p}, teleop::InputError);
  p = ou_params(1);
  p.sigma = -1.0;
  EXPECT_THROW(OuDelay{p}, teleop::InputError);
}

// ---------------------------------------------------------------------------------------
// Bad configurations: exit 2 naming the field (teleop sim and teleop check alike).

struct BadCase {
  const char* name;
  json profile;
  const char* csv;     // written as bad.csv next to the scenario when not null
  const char* field;   // expected in the message and as ConfigError::path()
  const char* phrase;  // expected in the message
};

class BadProfile : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadProfile, ExitsTwoNamingTheField) {
  const BadCase& c = GetParam();
  TempDir dir;
  if (c.csv) write_text(dir.path() / "bad.csv", c.csv);
  const json good = {{"type", "constant"}, {"value", 0.1}};
  const std::string cfg = write_scenario(dir.path(), c.profile, good);
  try {
    load_scenario(cfg);
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), c.field) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.phrase), std::string::npos) << e.what();
  }
  for (const char* cmd : {"sim ", "check "}) {
    const std::string extra =
        std::string(cmd) == "sim "
            ? " --duration 0.01 --quiet --out " + shell_quote((dir.path() / "o").string())
            : "";
    const CommandResult r = run_teleop(cmd + shell_quote(cfg) + extra);
    EXPECT_EQ(r.code, 2) << cmd << r.output;
    EXPECT_NE(r.output.find(std::string(c.field) + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.phrase), std::string::npos) << r.output;
  }
}

json trace_with(const char* file, const char* end = nullptr) {
  json p = {{"type", "trace"}, {"file", file}};
  if (end) p["end"] = end;
  return p;
}

json ou_with(const char* key, json value) {
  json p = {{"type", "ou"}, {"mean", 0.05}, {"sigma", 0.005}, {"tau", 0.1}, {"max", 0.2}};
  if (value.is_null())
    p.erase(key);
  else
    p[key] = value;
  return p;
}

INSTANTIATE_TEST_SUITE_P(
    TraceAndOu, BadProfile,
    ::testing::Values(BadCase{"TraceMissingFile", trace_with("nonexistent.csv"), nullptr,
                              "delay.forward.file", "missing (no such trace CSV)"},
                      BadCase{"TraceNoFileKey", json{{"type", "trace"}}, nullptr,
                              "delay.forward.file", "missing (required)"},
                      BadCase{"TraceTimesNotIncreasing", trace_with("bad.csv"),
                              "0,0.1\n1,0.2\n1,0.3\n", "delay.forward.file",
                              "bad.csv:3: times must increase strictly"},
                      BadCase{"TraceNegativeDelay", trace_with("bad.csv"), "t,d\n0,0.1\n1,-0.2\n",
                              "delay.forward.file", "bad.csv:3: a delay must be >= 0"},
                      BadCase{"TraceOneRow", trace_with("bad.csv"), "0,0.1\n", "delay.forward.file",
                              "at least 2 data rows"},
                      BadCase{"TraceThreeColumns", trace_with("bad.csv"), "0,0.1,3\n1,0.2,4\n",
                              "delay.forward.file", "expected 2 columns"},
                      BadCase{"TraceNotANumber", trace_with("bad.csv"), "0,0.1\n1,nan\n",
                              "delay.forward.file", "'nan' is not a finite number"},
                      BadCase{"TraceBadEnd", trace_with("bad.csv", "wrap"), "0,0.1\n1,0.2\n",
                              "delay.forward.end", "expected one of \"hold\", \"loop\""},
                      BadCase{"TraceUnknownKey",
                              json{{"type", "trace"}, {"file", "bad.csv"}, {"value", 1}},
                              "0,0.1\n1,0.2\n", "delay.forward.value", "unknown key"},
                      BadCase{"OuTauZero", ou_with("tau", 0.0), nullptr, "delay.forward.tau",
                              "expected a number in (0, 86400]"},
                      BadCase{"OuSigmaNegative", ou_with("sigma", -0.001), nullptr,
                              "delay.forward.sigma", "expected a number in [0, 10]"},
                      BadCase{"OuMaxBelowMean", ou_with("max", 0.01), nullptr, "delay.forward.max",
                              "expected max >= mean"},
                      BadCase{"OuMinAboveMean", ou_with("min", 0.06), nullptr, "delay.forward.min",
                              "expected min <= mean"},
                      BadCase{"OuMissingMax", ou_with("max", json()), nullptr, "delay.forward.max",
                              "missing (required)"},
                      BadCase{"OuDtZero", ou_with("dt", 0.0), nullptr, "delay.forward.dt",
                              "expected a number in [1e-06, 1]"},
                      BadCase{"OuMinNegative", ou_with("min", -0.01), nullptr, "delay.forward.min",
                              "expected a number in [0, 10]"},
                      BadCase{"OuUnknownKey", ou_with("value", 0.1), nullptr, "delay.forward.value",
                              "unknown key"},
                      BadCase{"UnknownType", json{{"type", "pareto"}}, nullptr,
                              "delay.forward.type", "\"trace\", \"ou\""}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
