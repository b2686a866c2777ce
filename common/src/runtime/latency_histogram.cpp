#include "latency_histogram.hpp"

#include <algorithm>
#include <cmath>

namespace teleop::runtime {

LatencyHistogram::LatencyHistogram(std::size_t bins, double bin_us)
    : bin_ns_(std::max<std::int64_t>(1, std::llround(bin_us * 1e3))),
      bins_(std::max<std::size_t>(bins, 1), 0),
      groups_((bins_.size() + kGroup - 1) / kGroup, 0) {}

void LatencyHistogram::count_in(std::int64_t ns, double us) noexcept {
  const std::int64_t bin = ns / bin_ns_;
  if (bin >= static_cast<std::int64_t>(bins_.size())) {
    ++overflow_;
  } else {
    ++bins_[static_cast<std::size_t>(bin)];
    ++groups_[static_cast<std::size_t>(bin) / kGroup];
  }
  if (count_ == 0 || us > max_us_) max_us_ = us;
  ++count_;
}

void LatencyHistogram::record(std::int64_t ns) noexcept {
  const std::int64_t e = std::max<std::int64_t>(ns, 0);
  count_in(e, static_cast<double>(e) * 1e-3);
}

void LatencyHistogram::add(double us) noexcept {
  if (!(us >= 0.0)) us = 0.0;  // early or NaN: counted as zero
  // Beyond ~292 years of ns the cast would overflow: such a value is in the overflow bin.
  constexpr double kMaxNs = 9.0e18;
  const double ns = us * 1e3;
  count_in(ns < kMaxNs ? static_cast<std::int64_t>(ns) : INT64_MAX, us);
}

void LatencyHistogram::merge(const LatencyHistogram& other) noexcept {
  if (other.count_ == 0 || other.bins_.size() != bins_.size() || other.bin_ns_ != bin_ns_) return;
  for (std::size_t i = 0; i < bins_.size(); ++i) bins_[i] += other.bins_[i];
  for (std::size_t i = 0; i < groups_.size(); ++i) groups_[i] += other.groups_[i];
  overflow_ += other.overflow_;
  max_us_ = count_ ? std::max(max_us_, other.max_us_) : other.max_us_;
  count_ += other.count_;
}

double LatencyHistogram::percentile_us(double q) const noexcept {
  if (count_ == 0) return 0.0;
  const double n = static_cast<double>(count_);
  // Nearest rank; the 1e-9 keeps q·N = 99 from becoming rank 100 through rounding.
  std::uint64_t rank = static_cast<std::uint64_t>(std::max(0.0, std::ceil(q * n - 1e-9)));
  rank = std::clamp<std::uint64_t>(rank, 1, count_);
  std::uint64_t cum = 0;
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    if (cum + groups_[g] < rank) {
      cum += groups_[g];
      continue;
    }
    const std::size_t end = std::min(bins_.size(), (g + 1) * kGroup);
    for (std::size_t b = g * kGroup; b < end; ++b) {
      cum += bins_[b];
      if (cum >= rank) {
        const double upper_edge_us = static_cast<double>((b + 1) * bin_ns_) * 1e-3;
        return std::min(upper_edge_us, max_us_);
      }
    }
  }
  return max_us_;  // in the overflow bin
}

}  // namespace teleop::runtime
