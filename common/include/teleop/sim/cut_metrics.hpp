#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace teleop::sim {

/// The line a cutting task follows on a plane surface (docs/simulation.md §7; the Franka
/// cutting experiment, docs/models.md §10). Base frame, SI units.
struct CutTask {
  Eigen::Vector3d start{0.0, 0.0, 0.0}, end{1.0, 0.0, 0.0};  // m, on the surface
  Eigen::Vector3d normal{0.0, 0.0, 1.0};  // the surface's unit normal (deviation is in-plane)
  double force_threshold = 1.0;           // N: the tool cuts when F_e is above it
  double bin = 0.5e-3;                    // m: the resolution of "cut" along the line
};

/// What Fig. 8 of the paper shows, as numbers (docs/simulation.md §7).
struct CutMetrics {
  double length = 0.0;         // m, |end − start|
  double fraction_cut = 0.0;   // of the line's bins the tool passed while cutting
  int contact_losses = 0;      // cutting → not cutting, with cutting again later
  double longest_gap = 0.0;    // m: the longest uncut stretch between the first and last cut
  long ticks_cutting = 0;      // ticks with F_e above the threshold over the line
  double force_mean = 0.0;     // N, over those ticks (NaN when none)
  double force_std = 0.0;      // N
  double deviation_rms = 0.0;  // m: in-plane distance from the line, over those ticks
  double deviation_max = 0.0;  // m
};

/// Accumulates CutMetrics tick by tick: sized at construction, add() does not allocate.
/// The tool cuts at a tick when its true contact force exceeds the threshold and its
/// projection s on the line lies in [0, length]; the bin of s is then marked cut.
class CutMetricsAccumulator {
 public:
  explicit CutMetricsAccumulator(const CutTask& task);
  /// x: the tool point (m, base frame) and F_e (N) at one tick.
  void add(const Eigen::Vector3d& x, double force) noexcept;
  /// The tick's state as add() judged it.
  bool cutting() const noexcept { return cutting_; }
  CutMetrics result() const;

 private:
  CutTask task_;
  Eigen::Vector3d u_;  // unit vector start → end
  double length_;
  std::vector<char> cut_;
  bool cutting_ = false;
  long losses_pending_ = 0;  // transitions to not cutting since the last cutting tick
  int losses_ = 0;
  long n_ = 0;
  double f_sum_ = 0.0, f_sq_ = 0.0, dev_sq_ = 0.0, dev_max_ = 0.0;
};

/// The follower's tool path of a cutting task, as `teleop sim` records it from the tick
/// state and `teleop run` / `teleop merge` from the follower's log (docs/simulation.md §7):
/// kWidth values per tick, t (s), x, y, z (m), F_e (N), cutting (0/1), for `teleop report`.
/// The time is kept per row: a merged distributed run may lack ticks.
struct CutPath {
  static constexpr int kWidth = 6;
  std::vector<double> values;

  void reserve(std::size_t ticks) { values.reserve(ticks * kWidth); }
  /// One tick at run time t, after CutMetricsAccumulator::add judged it (cutting = its
  /// cutting()). No allocation within the reserved size.
  void append(double t, const Eigen::Vector3d& x, double force, bool cutting) {
    values.insert(values.end(), {t, x[0], x[1], x[2], force, cutting ? 1.0 : 0.0});
  }
  std::size_t ticks() const { return values.size() / kWidth; }
  /// cut_<controller>.csv: a header t,x,y,z,fe,cutting, then one row per tick. Throws
  /// RunError (exit 1) when the file cannot be written.
  void write_csv(const std::string& path) const;
};

}  // namespace teleop::sim
