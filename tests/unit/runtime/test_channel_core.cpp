// The channel's core without DDS (docs/channel.md; docs/system.md, "The channel"): loss and
// duplication models, the release scheduler r − d(r) = a with its FIFO fallback, queue
// overflow, the release-error percentiles, and no allocation on the relay path. Every
// time here is synthetic: nothing depends on the wall clock.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "teleop/delay/release_time.hpp"
#include "teleop/runtime/channel_core.hpp"
#include "teleop/util/error.hpp"

using teleop::testing::g_allocations;
using teleop::testing::g_counting;

namespace {

using namespace teleop;
using runtime::ChannelCore;
using runtime::ChannelCoreSetup;
using runtime::Direction;
using runtime::LatencyHistogram;
using runtime::LossModel;
using runtime::Released;
using runtime::ReleaseErrorHistogram;
using transport::WireState;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kEpoch = 1'700'000'000'000'000'000;  // some CLOCK_REALTIME t0

config::LossSpec bernoulli(double p) {
  config::LossSpec l;
  l.model = "bernoulli";
  l.p = p;
  return l;
}

config::LossSpec gilbert_elliott(double gb, double bg, double lg, double lb) {
  config::LossSpec l;
  l.model = "gilbert_elliott";
  l.p_good_to_bad = gb;
  l.p_bad_to_good = bg;
  l.loss_good = lg;
  l.loss_bad = lb;
  return l;
}

std::vector<bool> losses(LossModel m, int n) {
  std::vector<bool> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = m.next().lost;
  return v;
}

double rate(const std::vector<bool>& v) {
  double k = 0;
  for (bool b : v) k += b ? 1.0 : 0.0;
  return k / static_cast<double>(v.size());
}

double mean_burst_length(const std::vector<bool>& v) {
  long bursts = 0, lost = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!v[i]) continue;
    ++lost;
    if (i == 0 || !v[i - 1]) ++bursts;
  }
  return bursts ? static_cast<double>(lost) / static_cast<double>(bursts) : 0.0;
}

// ---------------------------------------------------------------------------------------
// Loss and duplication

TEST(ChannelLoss, NoneNeverLoses) {
  const auto v = losses(LossModel(config::LossSpec{}, 0.0, 1, 0), 10000);
  EXPECT_EQ(rate(v), 0.0);
}

TEST(ChannelLoss, BernoulliRateWithinStatisticalBoundsAndReproducibleForASeed) {
  const int n = 200'000;
  const double p = 0.2;
  const auto a = losses(LossModel(bernoulli(p), 0.0, 42, 0), n);
  const double sigma = std::sqrt(p * (1 - p) / n);  // ≈ 0.0009
  EXPECT_NEAR(rate(a), p, 5 * sigma);
  // No memory: bursts as short as for independent draws, 1 / (1 − p).
  EXPECT_NEAR(mean_burst_length(a), 1.0 / (1.0 - p), 0.02);

  EXPECT_EQ(losses(LossModel(bernoulli(p), 0.0, 42, 0), n), a);  // same seed: same losses
  EXPECT_NE(losses(LossModel(bernoulli(p), 0.0, 43, 0), n), a);  // other seed
  EXPECT_NE(losses(LossModel(bernoulli(p), 0.0, 42, 1), n), a);  // other stream
}

TEST(ChannelLoss, BernoulliExtremes) {
  EXPECT_EQ(rate(losses(LossModel(bernoulli(0.0), 0.0, 1, 0), 5000)), 0.0);
  EXPECT_EQ(rate(losses(LossModel(bernoulli(1.0), 0.0, 1, 0), 5000)), 1.0);
}

TEST(ChannelLoss, GilbertElliottProducesBurstsAtItsStationaryRate) {
  const int n = 500'000;
  const double gb = 0.02, bg = 0.25;  // mean burst 1 / 0.25 = 4 samples
  LossModel m(gilbert_elliott(gb, bg, 0.0, 1.0), 0.0, 7, 0);
  const double stationary = gb / (gb + bg);  // ≈ 0.074
  EXPECT_NEAR(m.stationary_loss(), stationary, 1e-15);
  const auto v = losses(m, n);
  EXPECT_NEAR(rate(v), stationary, 0.005);
  EXPECT_NEAR(mean_burst_length(v), 1.0 / bg, 0.15);
  // A Bernoulli loss of the same rate has bursts of about 1.08: these are bursts.
  EXPECT_GT(mean_burst_length(v), 3.0);
}

TEST(ChannelLoss, GilbertElliottWithLossyStatesMatchesItsStationaryRate) {
  const int n = 500'000;
  LossModel m(gilbert_elliott(0.05, 0.2, 0.01, 0.6), 0.0, 3, 0);
  const double pi_bad = 0.05 / 0.25;
  const double expected = (1 - pi_bad) * 0.01 + pi_bad * 0.6;  // 0.128
  EXPECT_NEAR(m.stationary_loss(), expected, 1e-15);
  EXPECT_NEAR(rate(losses(m, n)), expected, 0.005);
}

TEST(ChannelLoss, GilbertElliottStartsGoodAndStaysThereWithoutTransitions) {
  LossModel m(gilbert_elliott(0.0, 0.3, 0.0, 1.0), 0.0, 1, 0);
  EXPECT_EQ(rate(losses(m, 10000)), 0.0);
  EXPECT_FALSE(m.in_bad_state());
}

TEST(ChannelLoss, DuplicationRateAndOnlyOfSamplesThatAreNotLost) {
  const int n = 200'000;
  LossModel m(bernoulli(0.1), 0.3, 11, 0);
  long kept = 0, dup = 0;
  for (int i = 0; i < n; ++i) {
    const auto o = m.next();
    ASSERT_FALSE(o.lost && o.duplicated);
    if (!o.lost) ++kept;
    if (o.duplicated) ++dup;
  }
  const double r = static_cast<double>(dup) / static_cast<double>(kept);
  EXPECT_NEAR(r, 0.3, 5 * std::sqrt(0.3 * 0.7 / static_cast<double>(kept)));
}

TEST(ChannelLoss, DuplicationDoesNotChangeWhichSamplesAreLost) {
  // Three draws per sample whatever the settings: turning duplication on keeps the
  // loss pattern of a seed.
  EXPECT_EQ(losses(LossModel(bernoulli(0.3), 0.0, 5, 2), 20000),
            losses(LossModel(bernoulli(0.3), 0.5, 5, 2), 20000));
}

TEST(ChannelLoss, RejectsAnUnknownModelAndProbabilitiesOutsideTheUnitInterval) {
  config::LossSpec bad;
  bad.model = "burst";
  EXPECT_THROW(LossModel(bad, 0.0, 1, 0), teleop::InputError);
  EXPECT_THROW(LossModel(bernoulli(1.5), 0.0, 1, 0), teleop::InputError);
  EXPECT_THROW(LossModel(bernoulli(0.1), -0.1, 1, 0), teleop::InputError);
  EXPECT_THROW(LossModel(gilbert_elliott(0.1, 2.0, 0, 1), 0.0, 1, 0), teleop::InputError);
}

// ---------------------------------------------------------------------------------------
// Release-error histogram

TEST(ReleaseErrorHistogram, PercentilesOfKnownData) {
  ReleaseErrorHistogram h;
  EXPECT_EQ(h.percentile_us(0.5), 0.0);
  EXPECT_EQ(h.max_us(), 0.0);
  // 100 errors: 0.5 µs, 1.5 µs, ..., 99.5 µs, in bins 0..99, recorded out of order.
  for (int i = 99; i >= 0; --i) h.record(i * 1000 + 500);
  EXPECT_EQ(h.count(), 100u);
  EXPECT_DOUBLE_EQ(h.percentile_us(0.50), 50.0);  // 50th smallest is 49.5 µs: bin [49, 50)
  EXPECT_DOUBLE_EQ(h.percentile_us(0.99), 99.0);  // 99th is 98.5 µs
  EXPECT_DOUBLE_EQ(h.percentile_us(1.00), 99.5);  // capped by the exact maximum
  EXPECT_DOUBLE_EQ(h.percentile_us(0.01), 1.0);
  EXPECT_DOUBLE_EQ(h.max_us(), 99.5);
}

TEST(ReleaseErrorHistogram, SkewedDataAcrossGroupsAndTheOverflowBin) {
  ReleaseErrorHistogram h;
  for (int i = 0; i < 980; ++i) h.record(20'000);     // 20 µs
  for (int i = 0; i < 15; ++i) h.record(5'000'000);   // 5 ms
  for (int i = 0; i < 5; ++i) h.record(250'000'000);  // 250 ms: beyond the 100 ms bins
  EXPECT_DOUBLE_EQ(h.percentile_us(0.50), 21.0);
  EXPECT_DOUBLE_EQ(h.percentile_us(0.98), 21.0);        // rank 980
  EXPECT_DOUBLE_EQ(h.percentile_us(0.99), 5001.0);      // rank 990
  EXPECT_DOUBLE_EQ(h.percentile_us(0.999), 250'000.0);  // rank 999: overflow → the maximum
  EXPECT_DOUBLE_EQ(h.max_us(), 250'000.0);
  h.record(-3000);  // a negative error counts as 0
  EXPECT_EQ(h.count(), 1001u);
  EXPECT_DOUBLE_EQ(h.percentile_us(0.0005), 1.0);
}

TEST(ReleaseErrorHistogram, MergeAddsCountsAndKeepsTheMaximum) {
  ReleaseErrorHistogram a, b;
  for (int i = 0; i < 10; ++i) a.record(1'500);
  for (int i = 0; i < 30; ++i) b.record(7'200);
  a.merge(b);
  EXPECT_EQ(a.count(), 40u);
  EXPECT_DOUBLE_EQ(a.percentile_us(0.25), 2.0);
  EXPECT_DOUBLE_EQ(a.percentile_us(0.26), 7.2);  // bin edge 8 µs capped by the max 7.2 µs
  EXPECT_DOUBLE_EQ(a.max_us(), 7.2);
}

// The endpoints' histograms are the same class (runtime/latency_histogram.hpp), with the
// same nearest-rank rule: with 150 values 0.5, 1.5, …, 149.5 µs, p99 is rank
// ceil(0.99 · 150) = 149, the bin [148, 149) µs, so 149 µs (the endpoints' old rule,
// floor(q · (N − 1)) + 1 = rank 148, gave 148 µs).
TEST(LatencyHistogram, EndpointHistogramsUseTheNearestRankRule) {
  LatencyHistogram h(100'000, 1.0);
  for (int i = 0; i < 150; ++i) h.add(i + 0.5);
  EXPECT_DOUBLE_EQ(h.percentile_us(0.99), 149.0);
  EXPECT_DOUBLE_EQ(h.percentile_us(0.50), 75.0);  // rank 75
  EXPECT_DOUBLE_EQ(h.max_us(), 149.5);
  h.add(std::nan(""));  // NaN and early wake-ups count as 0
  h.add(-4.0);
  EXPECT_EQ(h.count(), 152u);
  EXPECT_DOUBLE_EQ(h.percentile_us(0.01), 1.0);
}

TEST(LatencyHistogram, WideBinsAndTheOverflowBin) {
  LatencyHistogram h(250'000, 20.0);  // the one-way delays': 20 µs bins up to 5 s
  for (int i = 0; i < 99; ++i) h.add(1'010.0);  // bin [1000, 1020) µs
  h.add(7.5e6);                                 // 7.5 s: beyond the bins
  EXPECT_DOUBLE_EQ(h.percentile_us(0.99), 1'020.0);
  EXPECT_DOUBLE_EQ(h.percentile_us(1.0), 7.5e6);  // the overflow bin gives the maximum
  EXPECT_DOUBLE_EQ(h.max_us(), 7.5e6);
}

// ---------------------------------------------------------------------------------------
// Scheduler

std::shared_ptr<const delay::DelayProfile> constant(double d) {
  return std::make_shared<delay::ConstantDelay>(d);
}
std::shared_ptr<const delay::DelayProfile> paper_profile() {  // 1 + 0.2 sin 2t + 0.3 cos t
  return std::make_shared<delay::SinesDelay>(
      1.0, std::vector<delay::SineTerm>{{0.2, 2.0, 0.0}, {0.3, 1.0, 1.5707963267948966}});
}

ChannelCoreSetup setup_with(std::shared_ptr<const delay::DelayProfile> fwd,
                            std::shared_ptr<const delay::DelayProfile> bwd,
                            std::vector<std::uint32_t> pairs, bool synchronized,
                            std::size_t capacity = 1024) {
  ChannelCoreSetup s;
  s.pairs = std::move(pairs);
  s.synchronized = synchronized;
  s.t0_realtime_ns = kEpoch;
  s.directions[0].profile = std::move(fwd);
  s.directions[1].profile = std::move(bwd);
  for (auto& d : s.directions) d.capacity = capacity;
  return s;
}

WireState sample(std::uint32_t pair, std::int64_t seq, std::int64_t t_send_run_ns) {
  WireState s;
  s.pair = pair;
  s.seq = seq;
  s.t_send_ns = kEpoch + t_send_run_ns;
  s.n_joints = 2;
  s.q[0] = 0.1 * static_cast<double>(seq);
  s.q[1] = -0.25;
  return s;
}

std::vector<Released> drain(ChannelCore& core, std::int64_t now_ns = INT64_MAX) {
  std::vector<Released> out;
  Released r;
  while (core.pop_due(now_ns, r)) out.push_back(r);
  return out;
}

TEST(ChannelScheduler, ReleasesInReleaseTimeOrderThenArrivalOrder) {
  ChannelCore core(setup_with(constant(0.1), constant(0.05), {0, 1, 2}, true));
  // Arrivals out of send order across pairs (each pair's own samples are in order).
  core.offer(Direction::kForward, sample(0, 1, 5 * kMs), kEpoch + 6 * kMs);
  core.offer(Direction::kForward, sample(1, 1, 1 * kMs), kEpoch + 7 * kMs);
  core.offer(Direction::kForward, sample(2, 1, 3 * kMs), kEpoch + 8 * kMs);
  core.offer(Direction::kForward, sample(1, 2, 5 * kMs), kEpoch + 9 * kMs);  // ties pair 0
  // Backward: 50 ms instead of 100 ms, so its sample sent at 40 ms is due at 90 ms.
  core.offer(Direction::kBackward, sample(0, 1, 40 * kMs), kEpoch + 41 * kMs);
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 5u);
  const std::int64_t want_release[] = {90, 101, 103, 105, 105};
  const std::uint32_t want_pair[] = {0, 1, 2, 0, 1};
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].release_ns, want_release[i] * kMs) << i;
    EXPECT_EQ(out[i].sample.pair, want_pair[i]) << i;
  }
  EXPECT_EQ(out[0].direction, Direction::kBackward);
  for (std::size_t i = 1; i < out.size(); ++i) EXPECT_EQ(out[i].direction, Direction::kForward);
}

TEST(ChannelScheduler, NothingIsReleasedBeforeItsTime) {
  ChannelCore core(setup_with(constant(0.2), constant(0.2), {0}, true));
  core.offer(Direction::kForward, sample(0, 1, 10 * kMs), kEpoch + 11 * kMs);
  std::int64_t next = 0;
  ASSERT_TRUE(core.next_release(next));
  EXPECT_EQ(next, 210 * kMs);
  Released r;
  EXPECT_FALSE(core.pop_due(210 * kMs - 1, r));
  EXPECT_EQ(core.counters(0, Direction::kForward).queued, 1u);
  EXPECT_TRUE(core.pop_due(210 * kMs, r));
  EXPECT_FALSE(core.next_release(next));
}

TEST(ChannelScheduler, SynchronizedReleaseSolvesTheRuleAgainstTheSendTime) {
  const auto d = paper_profile();
  ChannelCore core(setup_with(d, d, {3}, true, 20'000));
  // One sample per ms over 20 s; each takes 0.3 ms through the real network to arrive.
  for (std::int64_t k = 0; k < 20'000; ++k)
    core.offer(Direction::kForward, sample(3, k, k * kMs + 17), kEpoch + k * kMs + 300'000);
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 20'000u);
  std::int64_t last = INT64_MIN;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double r = static_cast<double>(out[i].release_ns) * 1e-9;
    const double t_send = static_cast<double>(static_cast<std::int64_t>(i) * kMs + 17) * 1e-9;
    ASSERT_EQ(out[i].sample.seq, static_cast<std::int64_t>(i));
    ASSERT_NEAR(r - d->delay(r), t_send, 1e-9) << i;
    ASSERT_NEAR(out[i].applied_delay_s, d->delay(r), 2e-9) << i;
    ASSERT_GT(out[i].release_ns, last);
    last = out[i].release_ns;
  }
  EXPECT_EQ(core.counters(0, Direction::kForward).fallbacks, 0u);
}

TEST(ChannelScheduler, UnsynchronizedReleaseSolvesTheRuleAgainstTheArrivalTime) {
  const auto d = paper_profile();
  ChannelCore core(setup_with(d, d, {0}, false, 2000));
  // The sender's clock is 3 s off: with clock_sync "none" t_send must not matter.
  for (std::int64_t k = 0; k < 2000; ++k)
    core.offer(Direction::kBackward, sample(0, k, k * 7 * kMs + 3'000 * kMs),
               kEpoch + k * 7 * kMs + 250'000);
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 2000u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double r = static_cast<double>(out[i].release_ns) * 1e-9;
    const double a = static_cast<double>(static_cast<std::int64_t>(i) * 7 * kMs + 250'000) * 1e-9;
    ASSERT_NEAR(r - d->delay(r), a, 1e-9) << i;
    ASSERT_EQ(out[i].direction, Direction::kBackward);
  }
}

TEST(ChannelScheduler, FifoFallbackKeepsTheOrderWhenTheRateReachesOne) {
  // d(t) = 3 + 2 sin t: ḋ = 2 cos t, below −1 on (2.09, 4.19) s where a + d(a) decreases.
  const auto d =
      std::make_shared<delay::SinesDelay>(3.0, std::vector<delay::SineTerm>{{2.0, 1.0, 0.0}});
  ChannelCore core(setup_with(d, d, {0}, true, 6000));
  for (std::int64_t k = 0; k < 6000; ++k)
    core.offer(Direction::kForward, sample(0, k, k * kMs), kEpoch + k * kMs);
  const auto& c = core.counters(0, Direction::kForward);
  EXPECT_GT(c.fallbacks, 0u);  // the case is exercised
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 6000u);
  for (std::size_t i = 0; i < out.size(); ++i) {
    ASSERT_EQ(out[i].sample.seq, static_cast<std::int64_t>(i)) << "reordered at " << i;
    if (i > 0) {
      ASSERT_GE(out[i].release_ns, out[i - 1].release_ns);
    }
  }
  // The case is real: the solver's own answers go backwards in this range, so without
  // the FIFO clamp the samples would have been reordered.
  bool solver_goes_back = false;
  double last = -1e9;
  for (int k = 0; k < 6000; ++k) {
    const double r = delay::release_time(*d, k * 1e-3).time;
    if (r < last - 1e-6) solver_goes_back = true;
    last = r;
  }
  EXPECT_TRUE(solver_goes_back);
}

TEST(ChannelScheduler, OverflowIsCountedAsDropped) {
  ChannelCore core(setup_with(constant(1.0), constant(1.0), {0}, true, 4));
  EXPECT_EQ(core.capacity(Direction::kForward), 4u);
  for (std::int64_t k = 0; k < 6; ++k) {
    const auto r = core.offer(Direction::kForward, sample(0, k, k * kMs), kEpoch + k * kMs);
    EXPECT_EQ(r.queued, k < 4 ? 1 : 0) << k;
  }
  const auto& c = core.counters(0, Direction::kForward);
  EXPECT_EQ(c.received, 6u);
  EXPECT_EQ(c.dropped, 2u);
  EXPECT_EQ(c.overflow, 2u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.queued, 4u);
  // The other direction has its own slots.
  EXPECT_EQ(core.offer(Direction::kBackward, sample(0, 1, 0), kEpoch).queued, 1);
  // Released slots are reused.
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 5u);
  std::int64_t next_seq = 0;  // the first four forward samples went through, in order
  for (const Released& r : out) {
    if (r.direction == Direction::kForward) {
      EXPECT_EQ(r.sample.seq, next_seq++);
    }
  }
  EXPECT_EQ(next_seq, 4);
  EXPECT_EQ(core.offer(Direction::kForward, sample(0, 9, 9 * kMs), kEpoch + 9 * kMs).queued, 1);
  const auto rep = core.report(0, Direction::kForward);
  EXPECT_EQ(rep.dropped, 2u);
  EXPECT_EQ(rep.forwarded, 4u);
  EXPECT_EQ(rep.queue_depth, 1u);
}

// Issue 10: one sample with t_send far in the future (or INT64_MIN) held every later sample
// of its stream behind it through the FIFO clamp. Such samples are dropped and counted.
TEST(ChannelScheduler, ReleaseTimesOutsideTheDelayBoundsAreDroppedNotQueued) {
  ChannelCore core(setup_with(constant(0.1), constant(0.1), {0}, true));  // offset 0.1 s
  const std::int64_t hour = 3'600'000'000'000;
  const std::int64_t a = kEpoch + 1000 * kMs;  // the arrivals, run time 1 s
  WireState future = sample(0, 1, 1000 * kMs + hour);
  WireState minimum = sample(0, 2, 0);
  minimum.t_send_ns = INT64_MIN;
  WireState stale = sample(0, 3, 1000 * kMs - 201 * kMs);  // older than 0.1 + 0.1 s
  WireState ahead = sample(0, 4, 1000 * kMs + 101 * kMs);  // from beyond the clock offset
  for (const WireState& w : {future, minimum, stale, ahead})
    EXPECT_EQ(core.offer(Direction::kForward, w, a).queued, 0);
  const auto& c = core.counters(0, Direction::kForward);
  EXPECT_EQ(c.out_of_bounds, 4u);
  EXPECT_EQ(c.dropped, 4u);
  EXPECT_EQ(c.queued, 0u);
  // Right at the edges they pass; and the next samples are released on time, held back by
  // nothing.
  EXPECT_EQ(core.offer(Direction::kForward, sample(0, 5, 1000 * kMs - 199 * kMs), a).queued, 1);
  EXPECT_EQ(core.offer(Direction::kForward, sample(0, 6, 1000 * kMs + 99 * kMs), a).queued, 1);
  EXPECT_EQ(core.offer(Direction::kForward, sample(0, 7, 1001 * kMs), a + kMs).queued, 1);
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].release_ns, (1000 - 199 + 100) * kMs);
  EXPECT_EQ(out[1].release_ns, (1000 + 99 + 100) * kMs);
  EXPECT_EQ(out[2].release_ns, (1000 + 99 + 100) * kMs) << "FIFO: not before its predecessor";
  EXPECT_EQ(c.received, c.forwarded + c.dropped + c.queued);
}

// Issue 10: samples that never reached the channel (it was stopped) were counted nowhere.
TEST(ChannelScheduler, SeqGapsOfOneSessionAreCountedAsUpstreamLost) {
  ChannelCore core(setup_with(constant(0.01), constant(0.01), {0}, true));
  auto offer = [&](std::uint64_t session, std::int64_t seq) {
    WireState w = sample(0, seq, 0);
    w.session = session;
    w.t_send_ns = kEpoch + seq * kMs;
    core.offer(Direction::kForward, w, w.t_send_ns + 100'000);
  };
  const auto& c = core.counters(0, Direction::kForward);
  offer(7, 1);
  offer(7, 2);
  offer(7, 5);
  EXPECT_EQ(c.upstream_lost, 2u);
  offer(7, 4);  // late: nothing
  EXPECT_EQ(c.upstream_lost, 2u);
  WireState forged = sample(0, INT64_MAX, 0);
  forged.session = 7;
  forged.t_send_ns = kEpoch + 6 * kMs;
  core.offer(Direction::kForward, forged, forged.t_send_ns);
  EXPECT_EQ(c.upstream_lost, 2u) << "a jump elapsed time cannot explain counts nothing";
  offer(7, 6);
  EXPECT_EQ(c.upstream_lost, 2u) << "and the reference stayed on the real stream";
  offer(8, 100);  // a restarted sender: the count starts again from its seq
  offer(8, 103);
  EXPECT_EQ(c.upstream_lost, 4u);
  EXPECT_EQ(core.report(0, Direction::kForward).upstream_lost, 4u);
}

TEST(ChannelScheduler, SamplesOfOtherPairsAreIgnored) {
  ChannelCore core(setup_with(constant(0.1), constant(0.1), {2, 5}, true));
  EXPECT_FALSE(core.offer(Direction::kForward, sample(3, 1, 0), kEpoch).relayed);
  EXPECT_TRUE(core.offer(Direction::kForward, sample(5, 1, 0), kEpoch).relayed);
  EXPECT_EQ(core.ignored(), 1u);
  EXPECT_EQ(core.counters(0, Direction::kForward).received, 0u);
  EXPECT_EQ(core.counters(1, Direction::kForward).received, 1u);
  EXPECT_EQ(core.pair_index(5), 1);
  EXPECT_EQ(core.pair_index(3), -1);
}

TEST(ChannelScheduler, RelaysTheSampleUnchanged) {
  ChannelCore core(setup_with(constant(0.01), constant(0.01), {0}, true));
  WireState s = sample(0, 77, 4 * kMs);
  s.role = transport::kWireFollower;
  s.echo_seq = 70;
  s.echo_t_send_ns = 123456789;
  s.echo_hold_ns = 4321;
  s.mode = transport::kWireEngaged;
  s.n_force = 2;
  s.force[1] = 3.5;
  s.tau[0] = -1.25;
  s.qd[1] = 0.5;
  s.t_receive_ns = kEpoch + 5 * kMs;
  core.offer(Direction::kBackward, s, s.t_receive_ns);
  const auto out = drain(core);
  ASSERT_EQ(out.size(), 1u);
  const WireState& o = out[0].sample;
  EXPECT_EQ(o.seq, 77);
  EXPECT_EQ(o.role, s.role);
  EXPECT_EQ(o.echo_seq, 70);
  EXPECT_EQ(o.echo_t_send_ns, s.echo_t_send_ns);
  EXPECT_EQ(o.echo_hold_ns, 4321);
  EXPECT_EQ(o.t_send_ns, s.t_send_ns);
  EXPECT_EQ(o.n_joints, 2);
  EXPECT_EQ(o.n_force, 2);
  EXPECT_EQ(o.q, s.q);
  EXPECT_EQ(o.qd, s.qd);
  EXPECT_EQ(o.tau, s.tau);
  EXPECT_EQ(o.force, s.force);
}

TEST(ChannelScheduler, DuplicatesAreReleasedTogetherAndCountersBalance) {
  ChannelCoreSetup s = setup_with(constant(0.02), constant(0.02), {0, 1}, true, 20'000);
  s.directions[0].loss = bernoulli(0.2);
  s.directions[0].duplicate = 0.25;
  s.directions[0].seed = 9;
  ChannelCore core(s);
  for (std::int64_t k = 0; k < 8000; ++k)
    for (std::uint32_t p = 0; p < 2; ++p)
      core.offer(Direction::kForward, sample(p, k, k * kMs), kEpoch + k * kMs + 100'000);
  // Half released: the balance holds with samples still queued.
  const auto first = drain(core, 4000 * kMs);
  for (std::size_t p = 0; p < 2; ++p) {
    const auto& c = core.counters(p, Direction::kForward);
    EXPECT_EQ(c.received + c.duplicated, c.forwarded + c.dropped + c.queued) << p;
    EXPECT_GT(c.queued, 0u);
    EXPECT_NEAR(static_cast<double>(c.lost) / static_cast<double>(c.received), 0.2, 0.02);
    EXPECT_NEAR(static_cast<double>(c.duplicated) / static_cast<double>(c.received - c.lost), 0.25,
                0.02);
  }
  const auto rest = drain(core);
  std::vector<Released> all = first;
  all.insert(all.end(), rest.begin(), rest.end());
  std::size_t pairs_of_copies = 0;
  for (std::size_t i = 1; i < all.size(); ++i)
    if (all[i].sample.pair == all[i - 1].sample.pair &&
        all[i].sample.seq == all[i - 1].sample.seq) {
      EXPECT_EQ(all[i].release_ns, all[i - 1].release_ns);
      ++pairs_of_copies;
    }
  EXPECT_EQ(pairs_of_copies, core.totals(Direction::kForward).duplicated);
  EXPECT_EQ(core.totals(Direction::kForward).forwarded, all.size());
  // Loss draws per pair: the two pairs do not lose the same samples.
  EXPECT_NE(core.counters(0, Direction::kForward).lost, core.counters(1, Direction::kForward).lost);
}

TEST(ChannelScheduler, ForwardAndBackwardDrawIndependentlyWithTheSameSeed) {
  ChannelCoreSetup s = setup_with(constant(0.01), constant(0.01), {0}, true, 2000);
  for (auto& d : s.directions) {
    d.loss = bernoulli(0.5);
    d.seed = 1;
  }
  ChannelCore core(s);
  std::vector<bool> fwd, bwd;
  for (std::int64_t k = 0; k < 2000; ++k) {
    fwd.push_back(core.offer(Direction::kForward, sample(0, k, k * kMs), kEpoch).queued == 0);
    bwd.push_back(core.offer(Direction::kBackward, sample(0, k, k * kMs), kEpoch).queued == 0);
  }
  EXPECT_NE(fwd, bwd);
  // And a second core with the same setup loses exactly the same samples.
  ChannelCore again(s);
  for (std::int64_t k = 0; k < 2000; ++k)
    ASSERT_EQ(again.offer(Direction::kForward, sample(0, k, k * kMs), kEpoch).queued == 0,
              fwd[static_cast<std::size_t>(k)]);
}

TEST(ChannelScheduler, EarlierHeadOnlyWhenTheNextReleaseMovesEarlier) {
  ChannelCore core(setup_with(constant(0.5), constant(0.1), {0}, true));
  EXPECT_TRUE(core.offer(Direction::kForward, sample(0, 1, 0), kEpoch).earlier_head);
  EXPECT_FALSE(core.offer(Direction::kForward, sample(0, 2, 1 * kMs), kEpoch).earlier_head);
  EXPECT_TRUE(core.offer(Direction::kBackward, sample(0, 1, 2 * kMs), kEpoch).earlier_head);
}

TEST(ChannelScheduler, ReportsAppliedDelayAndReleaseErrors) {
  ChannelCore core(setup_with(constant(0.25), constant(0.25), {4}, true));
  for (std::int64_t k = 0; k < 100; ++k)
    core.offer(Direction::kForward, sample(4, k, k * kMs), kEpoch + k * kMs);
  Released r;
  std::int64_t k = 0;
  while (core.pop_due(INT64_MAX, r))
    core.record_release_error(r, (k++) * 1000 + 400);  // 0.4..99.4 µs
  const auto rep = core.report(0, Direction::kForward);
  EXPECT_EQ(rep.pair, 4u);
  EXPECT_EQ(rep.direction, 0);
  EXPECT_EQ(rep.received, 100u);
  EXPECT_EQ(rep.forwarded, 100u);
  EXPECT_EQ(rep.queue_depth, 0u);
  EXPECT_NEAR(rep.applied_delay_s, 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(rep.release_error_p50_us, 50.0);
  EXPECT_DOUBLE_EQ(rep.release_error_p99_us, 99.0);
  EXPECT_DOUBLE_EQ(rep.release_error_max_us, 99.4);
  EXPECT_EQ(core.report(0, Direction::kBackward).received, 0u);
  EXPECT_EQ(core.total_release_errors(Direction::kForward).count(), 100u);
}

TEST(ChannelScheduler, RejectsAnInvalidSetup) {
  EXPECT_THROW(ChannelCore(setup_with(constant(0.1), constant(0.1), {}, true)), teleop::InputError);
  EXPECT_THROW(ChannelCore(setup_with(constant(0.1), constant(0.1), {1, 1}, true)),
               teleop::InputError);
  EXPECT_THROW(ChannelCore(setup_with(constant(0.1), nullptr, {1}, true)), teleop::InputError);
  EXPECT_THROW(ChannelCore(setup_with(constant(0.1), constant(0.1), {1}, true, 0)),
               teleop::InputError);
}

TEST(ChannelScheduler, OfferAndReleaseDoNotAllocate) {
  ChannelCoreSetup s = setup_with(paper_profile(), constant(0.3), {0, 1}, true, 2000);
  s.directions[0].loss = gilbert_elliott(0.05, 0.3, 0.01, 0.8);
  s.directions[0].duplicate = 0.1;
  s.directions[1].loss = bernoulli(0.1);
  ChannelCore core(s);
  Released r;
  g_allocations = 0;
  g_counting = true;
  std::int64_t released = 0;
  for (std::int64_t k = 0; k < 5000; ++k) {  // 5 s at 1 kHz per pair and direction
    for (std::uint32_t p = 0; p < 3; ++p) {  // pair 2 is not relayed
      core.offer(Direction::kForward, sample(p, k, k * kMs), kEpoch + k * kMs);
      core.offer(Direction::kBackward, sample(p, k, k * kMs), kEpoch + k * kMs);
    }
    while (core.pop_due(k * kMs, r)) {
      core.record_release_error(r, 1234);
      ++released;
    }
    if (k % 100 == 0)
      for (std::size_t p = 0; p < 2; ++p) (void)core.report(p, Direction::kForward);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(released, 10'000);
  EXPECT_GT(core.totals(Direction::kForward).overflow,
            0u);  // 2000 slots < 2 pairs × ~1.3 s × 1 kHz
}

// ---------------------------------------------------------------------------------------
// Setup from a scenario

TEST(ChannelSetup, FromThePaperScenario) {
  const config::Scenario sc =
      config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json",
                            {"delay.backward.loss={\"model\":\"bernoulli\",\"p\":0.1}",
                             "delay.backward.seed=5", "runtime.clock_sync=none"});
  const ChannelCoreSetup s = runtime::make_channel_setup(sc, {0, 7}, kEpoch);
  EXPECT_FALSE(s.synchronized);
  EXPECT_EQ(s.t0_realtime_ns, kEpoch);
  ASSERT_TRUE(s.directions[0].profile && s.directions[1].profile);
  EXPECT_NEAR(s.directions[0].profile->upper_bound(), 1.5, 1e-12);
  EXPECT_NEAR(s.directions[0].profile->delay(0.0), 1.3, 1e-12);
  EXPECT_EQ(s.directions[1].loss.model, "bernoulli");
  EXPECT_EQ(s.directions[1].seed, 5u);
  // (1.5 s + 0.5 s) × 1 kHz per pair, two pairs, + 64.
  EXPECT_EQ(s.directions[0].capacity, 2u * 2000u + 64u);
  ChannelCore core(s);
  EXPECT_EQ(core.pairs().size(), 2u);
}

TEST(ChannelSetup, QueueCapacityGrowsWithBoundRatePairsAndDuplication) {
  EXPECT_EQ(runtime::queue_capacity(1.5, 1e-3, 1, 0.0), 2064u);
  EXPECT_EQ(runtime::queue_capacity(1.5, 1e-2, 1, 0.0), 2064u);  // at least 1 kHz
  EXPECT_EQ(runtime::queue_capacity(1.5, 5e-4, 1, 0.0), 4064u);  // 2 kHz
  EXPECT_EQ(runtime::queue_capacity(1.5, 1e-3, 3, 0.0), 6064u);
  EXPECT_EQ(runtime::queue_capacity(1.5, 1e-3, 1, 0.5), 3064u);
}

}  // namespace
