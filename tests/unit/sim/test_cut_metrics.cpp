// The cut metrics of docs/simulation.md §7 on synthetic tool paths whose answers are known:
// a full pass, a pass with a lift-off, a pass below the force threshold, and the final lift
// that is not a contact loss.
#include <gtest/gtest.h>

#include <cmath>

#include "teleop/sim/cut_metrics.hpp"
#include "teleop/util/error.hpp"

namespace {

using teleop::sim::CutMetrics;
using teleop::sim::CutMetricsAccumulator;
using teleop::sim::CutTask;
using V = Eigen::Vector3d;

CutTask task() {
  CutTask t;
  t.start = V(0.5, -0.15, 0.2);
  t.end = V(0.5, 0.15, 0.2);
  t.normal = V(0.0, 0.0, 1.0);
  t.force_threshold = 1.0;
  t.bin = 0.5e-3;
  return t;
}

/// The tool moves from y = −0.16 to 0.16 in 3200 ticks (0.1 mm per tick), at x offset dx
/// and 1 mm below the surface; force(y) gives F_e.
template <class F>
CutMetrics pass(double dx, F force) {
  CutMetricsAccumulator acc(task());
  for (int k = 0; k <= 3200; ++k) {
    const double y = -0.16 + 1e-4 * k;
    acc.add(V(0.5 + dx, y, 0.199), force(y));
  }
  return acc.result();
}

TEST(CutMetrics, FullPassCutsTheWholeLine) {
  const CutMetrics m = pass(0.002, [](double) { return 5.0; });
  EXPECT_NEAR(m.length, 0.3, 1e-12);
  EXPECT_EQ(m.fraction_cut, 1.0);
  EXPECT_EQ(m.contact_losses, 0);
  EXPECT_EQ(m.longest_gap, 0.0);
  EXPECT_NEAR(m.force_mean, 5.0, 1e-12);
  EXPECT_NEAR(m.force_std, 0.0, 1e-6);
  // In-plane deviation: the 2 mm x offset; the 1 mm depth along the normal does not count.
  EXPECT_NEAR(m.deviation_rms, 0.002, 1e-12);
  EXPECT_NEAR(m.deviation_max, 0.002, 1e-12);
  EXPECT_EQ(m.ticks_cutting, 3001);  // y in [−0.15, 0.15] only
}

TEST(CutMetrics, LiftOffLeavesAGapAndCountsALoss) {
  // No force for y in (0, 0.01): a 10 mm gap, one loss; the rest at 2 or 4 N alternating.
  const CutMetrics m = pass(0.0, [](double y) {
    if (y > 0.0 && y < 0.01) return 0.0;
    return std::fmod(std::fabs(y) * 1e4, 2.0) < 1.0 ? 2.0 : 4.0;
  });
  EXPECT_EQ(m.contact_losses, 1);
  EXPECT_NEAR(m.longest_gap, 0.010, 1e-3);
  EXPECT_NEAR(m.fraction_cut, 1.0 - 0.010 / 0.3, 2e-3);
  EXPECT_NEAR(m.force_mean, 3.0, 0.05);
  EXPECT_NEAR(m.force_std, 1.0, 0.05);
}

TEST(CutMetrics, BelowThresholdCutsNothing) {
  const CutMetrics m = pass(0.0, [](double) { return 0.5; });
  EXPECT_EQ(m.fraction_cut, 0.0);
  EXPECT_EQ(m.contact_losses, 0);
  EXPECT_EQ(m.ticks_cutting, 0);
  EXPECT_TRUE(std::isnan(m.force_mean));
}

TEST(CutMetrics, FinalLiftIsNotALoss) {
  // Cutting ends at y = 0.05 and never resumes: the far part is uncut, but no gap (the gap is
  // measured between the first and last cut) and no loss.
  const CutMetrics m = pass(0.0, [](double y) { return y < 0.05 ? 3.0 : 0.0; });
  EXPECT_EQ(m.contact_losses, 0);
  EXPECT_EQ(m.longest_gap, 0.0);
  EXPECT_NEAR(m.fraction_cut, 0.2 / 0.3, 2e-3);
}

TEST(CutMetrics, RejectsADegenerateLine) {
  CutTask t = task();
  t.end = t.start;
  EXPECT_THROW(CutMetricsAccumulator a(t), teleop::InputError);
}

}  // namespace
