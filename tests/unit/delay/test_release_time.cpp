// The channel's release rule r − d(r) = a (docs/system.md, "The channel") against the batch
// simulator's definition of a delayed signal (docs/models.md §1): a sample sent at a is
// visible at t exactly when t − d(t) ≥ a, i.e. from t = r on.
#include <gtest/gtest.h>

#include <random>

#include "teleop/delay/release_time.hpp"

namespace {

using namespace teleop::delay;

SinesDelay paper_profile() {
  return SinesDelay(1.0, {{0.2, 2.0, 0.0}, {0.3, 1.0, 1.5707963267948966}});
}

TEST(ReleaseTime, ConstantDelayAddsTheDelay) {
  const ConstantDelay d(0.1);
  const Release r = release_time(d, 3.25);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.time, 3.35, 1e-12);
}

TEST(ReleaseTime, SolvesTheRuleForThePapersProfile) {
  const SinesDelay d = paper_profile();  // max |ḋ| = 0.7 < 1
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> arrival(0.0, 60.0);
  for (int i = 0; i < 2000; ++i) {
    const double a = arrival(rng);
    const Release r = release_time(d, a);
    ASSERT_TRUE(r.converged) << a;
    EXPECT_NEAR(r.time - d.delay(r.time), a, 1e-11) << a;  // the rule itself
    EXPECT_LE(r.iterations, 10) << a;                      // Newton: a few steps
    // Visibility in the receiver's terms: not yet 1 µs before r, visible 1 µs after.
    EXPECT_LT((r.time - 1e-6) - d.delay(r.time - 1e-6), a);
    EXPECT_GE((r.time + 1e-6) - d.delay(r.time + 1e-6), a);
  }
}

TEST(ReleaseTime, ReleasesKeepTheSendOrderWhileTheDelayChangesSlowerThanTime) {
  const SinesDelay d = paper_profile();
  double last = -1.0;
  for (int k = 0; k < 30000; ++k) {  // every 1 ms tick of the paper scenario
    const double r = release_time(d, k * 1e-3).time;
    EXPECT_GT(r, last) << k;
    last = r;
  }
}

TEST(ReleaseTime, FallsBackToArrivalPlusDelayWhenTheRateReachesOne) {
  // d(t) = 1 + 2 sin t has |ḋ| up to 2: around t = 0 the rate is 2, Newton has no
  // guarantee, and the rule has no unique solution; the FIFO fallback is used.
  const SinesDelay d(3.0, {{2.0, 1.0, 0.0}});
  const Release r = release_time(d, -1.0);
  EXPECT_FALSE(r.converged);
  EXPECT_DOUBLE_EQ(r.time, -1.0 + d.delay(-1.0));
}

}  // namespace
