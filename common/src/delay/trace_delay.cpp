#include "teleop/delay/trace_delay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "teleop/util/error.hpp"
#include "teleop/util/numeric_csv.hpp"

namespace teleop::delay {

TraceRows read_trace_csv(const std::string& path) {
  TraceRows rows;
  for (const util::NumericCsvRow& r : util::read_numeric_csv(path, "trace CSV")) {
    auto fail = [&](const std::string& what) {
      throw InputError(util::csv_error(path, r.line, what));
    };
    const std::vector<double>& row = r.values;
    if (row.size() != 2)
      fail("expected 2 columns (t, delay in s), got " + std::to_string(row.size()));
    if (!rows.times.empty() && !(row[0] > rows.times.back())) fail("times must increase strictly");
    if (row[1] < 0.0) {
      std::ostringstream v;
      v << row[1];
      fail("a delay must be >= 0, got " + v.str());
    }
    rows.times.push_back(row[0]);
    rows.delays.push_back(row[1]);
  }
  if (rows.times.size() < 2)
    throw InputError(path + ": expected at least 2 data rows, got " +
                     std::to_string(rows.times.size()));
  return rows;
}

void validate_trace(const TraceRows& rows) {
  if (rows.times.size() != rows.delays.size())
    throw InputError("trace: as many times as delays expected");
  if (rows.times.size() < 2) throw InputError("trace: at least 2 rows expected");
  for (size_t i = 0; i < rows.times.size(); ++i) {
    const std::string where = "trace row " + std::to_string(i) + ": ";
    if (!std::isfinite(rows.times[i]) || !std::isfinite(rows.delays[i]))
      throw InputError(where + "not finite");
    if (rows.delays[i] < 0.0) throw InputError(where + "negative delay");
    if (i > 0 && !(rows.times[i] > rows.times[i - 1]))
      throw InputError(where + "times must increase strictly");
  }
}

TraceDelay::TraceDelay(TraceRows rows, TraceEnd end, std::string label)
    : rows_(std::move(rows)), end_(end), label_(std::move(label)) {
  validate_trace(rows_);
  const auto mm = std::minmax_element(rows_.delays.begin(), rows_.delays.end());
  d_min_ = *mm.first;
  d_max_ = *mm.second;
}

std::unique_ptr<DelayProfile> TraceDelay::clone() const {
  return std::make_unique<TraceDelay>(rows_, end_, label_);
}

size_t TraceDelay::segment(double u) const noexcept {
  const auto& T = rows_.times;
  const auto it = std::upper_bound(T.begin(), T.end(), u);  // first time > u
  size_t i = it == T.begin() ? 0 : static_cast<size_t>(it - T.begin()) - 1;
  return std::min(i, T.size() - 2);
}

double TraceDelay::slope(size_t i) const noexcept {
  return (rows_.delays[i + 1] - rows_.delays[i]) / (rows_.times[i + 1] - rows_.times[i]);
}

double TraceDelay::wrap(double t) const noexcept {
  const double t0 = rows_.times.front(), period = span();
  double x = std::fmod(t - t0, period);  // exact; in (−period, period)
  if (x < 0.0) x += period;
  const double u = t0 + x;
  return u < rows_.times.back() ? u : t0;  // x + period may round up to period
}

double TraceDelay::delay(double t) const noexcept {
  const auto& T = rows_.times;
  const auto& D = rows_.delays;
  double u = t;
  if (end_ == TraceEnd::kHold) {
    if (!(t > T.front())) return D.front();  // also NaN: the first row
    if (t >= T.back()) return D.back();
  } else if (!(t >= T.front() && t < T.back())) {
    u = wrap(t);  // the last row's time is the next period's start
  }
  const size_t i = segment(u);
  // At u = t_i the weight is exactly 0: the row's delay is reproduced bit for bit.
  const double w = (u - T[i]) / (T[i + 1] - T[i]);
  return D[i] + w * (D[i + 1] - D[i]);
}

double TraceDelay::rate(double t) const noexcept {
  const auto& T = rows_.times;
  double u = t;
  if (end_ == TraceEnd::kHold) {
    if (!(t >= T.front()) || t >= T.back()) return 0.0;
  } else if (!(t >= T.front() && t < T.back())) {
    u = wrap(t);
  }
  return slope(segment(u));
}

double TraceDelay::max_delay(double t0, double t1) const {
  if (t1 < t0) std::swap(t0, t1);
  double m = std::max(delay(t0), delay(t1));
  const auto& T = rows_.times;
  const auto& D = rows_.delays;
  if (end_ == TraceEnd::kHold) {
    for (size_t i = 0; i < T.size(); ++i)
      if (T[i] > t0 && T[i] < t1) m = std::max(m, D[i]);
    return m;
  }
  const double period = span();
  if (t1 - t0 >= period) return d_max_;
  // The rows of the periods that overlap (t0, t1); the last row stands for the left
  // limit at each wrap, which is the supremum there.
  const double m0 = std::floor((t0 - T.front()) / period) - 1.0;
  const double m1 = std::floor((t1 - T.front()) / period) + 1.0;
  for (double p = m0; p <= m1; p += 1.0)
    for (size_t i = 0; i < T.size(); ++i) {
      const double ti = T[i] + p * period;
      if (ti > t0 && ti < t1) m = std::max(m, D[i]);
    }
  return m;
}

double TraceDelay::max_abs_rate(double t0, double t1) const {
  if (t1 < t0) std::swap(t0, t1);
  const auto& T = rows_.times;
  const auto& D = rows_.delays;
  const size_t n_seg = T.size() - 1;
  double m = std::fabs(rate(t0));  // the segment holding t0 (0 in a held end)
  if (end_ == TraceEnd::kHold) {
    for (size_t i = 0; i < n_seg; ++i)
      if (T[i] <= t1 && T[i + 1] > t0) m = std::max(m, std::fabs(slope(i)));
    return m;
  }
  const double period = span();
  const bool jumps = D.back() != D.front();
  if (t1 - t0 >= period) {
    if (jumps) return std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n_seg; ++i) m = std::max(m, std::fabs(slope(i)));
    return m;
  }
  const double m0 = std::floor((t0 - T.front()) / period) - 1.0;
  const double m1 = std::floor((t1 - T.front()) / period) + 1.0;
  for (double p = m0; p <= m1; p += 1.0) {
    const double w = T.front() + p * period;  // d jumps from D.back() to D.front() at w
    if (jumps && w > t0 && w <= t1) return std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n_seg; ++i)
      if (T[i] + p * period <= t1 && T[i + 1] + p * period > t0)
        m = std::max(m, std::fabs(slope(i)));
  }
  return m;
}

std::string TraceDelay::describe() const {
  std::ostringstream s;
  s << "trace";
  if (!label_.empty()) s << " " << label_;
  s << " (" << rows_.times.size() << " rows, t " << rows_.times.front() << " .. "
    << rows_.times.back() << " s, " << (end_ == TraceEnd::kLoop ? "loop" : "hold") << "), d in ["
    << d_min_ << ", " << d_max_ << "] s";
  return s.str();
}

}  // namespace teleop::delay
