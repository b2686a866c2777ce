#pragma once

// The one histogram of the runtime: loop wake-up lateness, tick work, one-way delays
// (teleop-leader, teleop-follower) and release errors (teleop-channel). Fixed bins of a
// whole number of ns plus one overflow bin, the exact maximum kept apart. Recording is
// O(1), allocation-free and never throws (the bins are allocated once, by the
// constructor); percentiles are read after the run or by a reporting thread that
// tolerates a slightly torn view.
//
// The percentile rule (docs/channel.md, "Statistics"; docs/runtime.md, "Files"): nearest rank. The q-quantile of N
// values is the upper edge of the bin that holds the ceil(q·N)-th smallest value (rank
// clamped to 1..N), never more than the exact maximum, and the maximum itself when that
// value is in the overflow bin; 0 when empty. So "p99 = 50 µs" means: at least 99 % of
// the values were below 50 µs (to the bin width), none of them needed to be exactly 50.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace teleop::runtime {

class LatencyHistogram {
 public:
  static constexpr std::size_t kGroup = 100;  // bins per group: a percentile walks groups first

  /// `bins` bins of `bin_us` µs each, covering [0, bins · bin_us); larger values go to the
  /// overflow bin. The default, 1 µs bins up to 100 ms, is the release errors'.
  explicit LatencyHistogram(std::size_t bins = 100'000, double bin_us = 1.0);

  /// A value in ns; negative (early) counts as 0.
  void record(std::int64_t ns) noexcept;
  /// A value in µs; negative or NaN counts as 0.
  void add(double us) noexcept;
  /// Adds other's counts (the same bins: a histogram made with the same arguments).
  void merge(const LatencyHistogram& other) noexcept;

  std::uint64_t count() const noexcept { return count_; }
  /// The q-quantile (0 < q ≤ 1) in µs by the nearest-rank rule above.
  double percentile_us(double q) const noexcept;
  /// The exact maximum in µs; 0 when empty.
  double max_us() const noexcept { return count_ ? max_us_ : 0.0; }
  /// Old names of percentile_us and max_us, kept for code written against them.
  double percentile(double q) const noexcept { return percentile_us(q); }
  double max() const noexcept { return max_us(); }

 private:
  void count_in(std::int64_t ns, double us) noexcept;

  std::int64_t bin_ns_;
  std::vector<std::uint32_t> bins_;
  std::vector<std::uint64_t> groups_;  // sums of kGroup consecutive bins
  std::uint64_t overflow_ = 0;         // values ≥ bins · bin_ns
  std::uint64_t count_ = 0;
  double max_us_ = 0.0;
};

/// The channel's name for it (1 µs bins up to 100 ms, the defaults).
using ReleaseErrorHistogram = LatencyHistogram;

}  // namespace teleop::runtime
