#pragma once

#include <string>
#include <vector>

#include "teleop/delay/piecewise_linear_delay.hpp"

namespace teleop::delay {

/// What a trace does after its last row (and before its first).
enum class TraceEnd {
  kHold,  // d stays at the first row's delay before it and at the last row's after it
  kLoop,  // d repeats with period t_last − t_first; row 0 follows the last row
};

/// The rows of a delay trace: times (s, strictly increasing) and one-way delays (s, ≥ 0).
struct TraceRows {
  std::vector<double> times;
  std::vector<double> delays;
};

/// Reads a trace CSV: two columns `t, delay` in seconds, one row per line. The first line
/// is a header if its first cell is not a number; empty lines and lines starting with `#`
/// are skipped. Checks ≥ 2 rows, finite numbers, strictly increasing times and delays ≥ 0.
/// Throws InputError (exit 2) "FILE:LINE: what" (the config layer turns it into a
/// ConfigError at the profile's `file` field).
TraceRows read_trace_csv(const std::string& path);

/// Checks rows as read_trace_csv does; throws InputError (exit 2) naming the row.
void validate_trace(const TraceRows& rows);

/// A recorded one-way delay d(t), linearly interpolated between rows (docs/system.md,
/// "The channel": "trace"). At every row time t_i, d(t_i) is the row's delay exactly. rate(t)
/// is the right derivative: the slope of the segment [t_i, t_i+1) that contains t. A trace
/// may break |ḋ| < 1 (a steep rise between two rows); the channel then releases FIFO
/// (release_time.hpp). Evaluation is a binary search: const, thread-safe, no allocation.
class TraceDelay final : public PiecewiseLinearDelay {
 public:
  /// rows must pass validate_trace (throws InputError (exit 2) otherwise). label names
  /// the source in describe(), e.g. the file.
  TraceDelay(TraceRows rows, TraceEnd end, std::string label = "");

  double delay(double t) const noexcept override;
  double rate(double t) const noexcept override;
  double upper_bound() const noexcept override { return d_max_; }
  std::string describe() const override;
  std::unique_ptr<DelayProfile> clone() const override;
  double max_delay(double t0, double t1) const override;
  double max_abs_rate(double t0, double t1) const override;

  /// min of d over all t (s).
  double lower_bound() const noexcept { return d_min_; }
  TraceEnd end() const noexcept { return end_; }
  const TraceRows& rows() const noexcept { return rows_; }
  /// t_last − t_first (s): the loop period.
  double span() const noexcept { return rows_.times.back() - rows_.times.front(); }

 private:
  /// Index i of the segment [t_i, t_i+1) holding u, for u in [t_first, t_last).
  size_t segment(double u) const noexcept;
  double slope(size_t i) const noexcept;
  /// u in [t_first, t_last) equivalent to t under looping (t outside [t_first, t_last)).
  double wrap(double t) const noexcept;

  TraceRows rows_;
  TraceEnd end_;
  std::string label_;
  double d_min_ = 0.0, d_max_ = 0.0;
};

}  // namespace teleop::delay
