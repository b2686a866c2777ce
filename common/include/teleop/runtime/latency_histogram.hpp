#pragma once

// A fixed-bin histogram of non-negative durations in microseconds, for loop wake-up
// lateness and release errors: add() is O(1) and allocation-free (the bins are allocated
// once), percentiles are read after the run or by a reporting thread that tolerates a
// slightly torn view.

#include <algorithm>
#include <cstdint>
#include <vector>

namespace teleop::runtime {

class LatencyHistogram {
 public:
  /// bins of bin_us each, covering [0, bins · bin_us); larger values land in the last bin
  /// but max() is exact.
  explicit LatencyHistogram(std::size_t bins = 100'000, double bin_us = 1.0)
      : bin_us_(bin_us), counts_(bins, 0) {}

  void add(double us) noexcept {
    if (!(us >= 0.0)) us = 0.0;  // early or NaN: counted as zero lateness
    const auto i = static_cast<std::size_t>(us / bin_us_);
    ++counts_[std::min(i, counts_.size() - 1)];
    ++n_;
    if (us > max_) max_ = us;
  }

  std::uint64_t count() const noexcept { return n_; }
  double max() const noexcept { return max_; }
  /// The q-quantile (0 ≤ q ≤ 1) as the upper edge of its bin, capped at max(); 0 if empty.
  double percentile(double q) const noexcept {
    if (n_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(q * static_cast<double>(n_ - 1)) + 1;
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < counts_.size(); ++i) {
      seen += counts_[i];
      if (seen >= rank) return std::min(static_cast<double>(i + 1) * bin_us_, max_);
    }
    return max_;
  }

 private:
  double bin_us_;
  std::vector<std::uint64_t> counts_;
  std::uint64_t n_ = 0;
  double max_ = 0.0;
};

}  // namespace teleop::runtime
