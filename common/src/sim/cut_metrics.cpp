#include "teleop/sim/cut_metrics.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "teleop/sim/trajectory_log.hpp"
#include "teleop/util/error.hpp"

namespace teleop::sim {

CutMetricsAccumulator::CutMetricsAccumulator(const CutTask& task) : task_(task) {
  const Eigen::Vector3d d = task.end - task.start;
  length_ = d.norm();
  if (!(length_ > 0.0)) throw InputError("cut: start and end must differ");
  if (!(task.bin > 0.0)) throw InputError("cut: bin must be > 0");
  u_ = d / length_;
  task_.normal.normalize();
  cut_.assign(static_cast<size_t>(std::ceil(length_ / task.bin)), 0);
}

void CutMetricsAccumulator::add(const Eigen::Vector3d& x, double force) noexcept {
  const Eigen::Vector3d r = x - task_.start;
  const double s = r.dot(u_);
  const bool now = force > task_.force_threshold && s >= 0.0 && s <= length_;
  if (now) {
    if (losses_pending_ > 0) losses_ += 1;  // contact came back: the earlier loss counts
    losses_pending_ = 0;
    const size_t b = std::min(cut_.size() - 1, static_cast<size_t>(s / task_.bin));
    cut_[b] = 1;
    // In-plane distance from the line: r without its components along the line and normal.
    const Eigen::Vector3d off = r - s * u_ - r.dot(task_.normal) * task_.normal;
    const double dev = off.norm();
    ++n_;
    f_sum_ += force;
    f_sq_ += force * force;
    dev_sq_ += dev * dev;
    dev_max_ = std::max(dev_max_, dev);
  } else if (cutting_) {
    losses_pending_ = 1;
  }
  cutting_ = now;
}

CutMetrics CutMetricsAccumulator::result() const {
  CutMetrics m;
  m.length = length_;
  long cut = 0, first = -1, last = -1;
  for (size_t b = 0; b < cut_.size(); ++b)
    if (cut_[b]) {
      ++cut;
      if (first < 0) first = static_cast<long>(b);
      last = static_cast<long>(b);
    }
  m.fraction_cut = static_cast<double>(cut) / static_cast<double>(cut_.size());
  long gap = 0, run = 0;
  for (long b = first; b >= 0 && b <= last; ++b) {
    run = cut_[static_cast<size_t>(b)] ? 0 : run + 1;
    gap = std::max(gap, run);
  }
  m.longest_gap = static_cast<double>(gap) * task_.bin;
  m.contact_losses = losses_;
  m.ticks_cutting = n_;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (n_ > 0) {
    const double n = static_cast<double>(n_);
    m.force_mean = f_sum_ / n;
    m.force_std = std::sqrt(std::max(0.0, f_sq_ / n - m.force_mean * m.force_mean));
    m.deviation_rms = std::sqrt(dev_sq_ / n);
    m.deviation_max = dev_max_;
  } else {
    m.force_mean = m.force_std = m.deviation_rms = m.deviation_max = nan;
  }
  return m;
}

void CutPath::write_csv(const std::string& path) const {
  std::ofstream f(path);
  if (!f) throw RunError(path + ": cannot open for writing");
  std::string line = "t,x,y,z,fe,cutting\n";
  f << line;
  for (std::size_t k = 0; k < ticks(); ++k) {
    line.clear();
    for (std::size_t c = 0; c < kWidth; ++c) {
      if (c > 0) line += ',';
      append_number(line, values[k * kWidth + c]);
    }
    line += '\n';
    f << line;
  }
  f.close();
  if (!f) throw RunError(path + ": write failed (disk full?)");
}

}  // namespace teleop::sim
