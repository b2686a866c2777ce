#include "channel_core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "teleop/delay/release_time.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {
namespace {

void check_unit(const char* what, double p) {
  if (!(p >= 0.0 && p <= 1.0))
    throw InputError(std::string(what) + ": expected a probability in [0, 1], got " +
                     std::to_string(p));
}

}  // namespace

const char* direction_name(Direction d) noexcept {
  return d == Direction::kForward ? "forward" : "backward";
}

// ---------------------------------------------------------------------------------------
// LossModel

LossModel::LossModel(const config::LossSpec& loss, double duplicate, std::uint64_t seed,
                     std::uint64_t stream)
    : spec_(loss), duplicate_(duplicate) {
  if (loss.model == "none") {
    model_ = Model::kNone;
  } else if (loss.model == "bernoulli") {
    model_ = Model::kBernoulli;
    check_unit("loss.p", loss.p);
  } else if (loss.model == "gilbert_elliott") {
    model_ = Model::kGilbertElliott;
    check_unit("loss.p_good_to_bad", loss.p_good_to_bad);
    check_unit("loss.p_bad_to_good", loss.p_bad_to_good);
    check_unit("loss.loss_good", loss.loss_good);
    check_unit("loss.loss_bad", loss.loss_bad);
  } else {
    throw InputError(
        "loss.model: expected one of \"none\", \"bernoulli\", "
        "\"gilbert_elliott\", got \"" +
        loss.model + "\"");
  }
  check_unit("duplicate", duplicate);
  // seed_seq spreads (seed, stream) over the whole engine state: streams with the same
  // seed and neighbouring ids are still independent.
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(stream), static_cast<std::uint32_t>(stream >> 32),
                    0x7e1e09u};
  rng_.seed(seq);
}

double LossModel::uniform() noexcept {
  // Not std::uniform_real_distribution: its algorithm is the library's choice, and a
  // seed must give the same losses everywhere.
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

LossModel::Outcome LossModel::next() noexcept {
  const double u_step = uniform(), u_loss = uniform(), u_dup = uniform();
  Outcome out;
  switch (model_) {
    case Model::kNone:
      break;
    case Model::kBernoulli:
      out.lost = u_loss < spec_.p;
      break;
    case Model::kGilbertElliott:
      out.lost = u_loss < (bad_ ? spec_.loss_bad : spec_.loss_good);
      bad_ = bad_ ? !(u_step < spec_.p_bad_to_good) : (u_step < spec_.p_good_to_bad);
      break;
  }
  out.duplicated = !out.lost && u_dup < duplicate_;
  return out;
}

double LossModel::stationary_loss() const noexcept {
  switch (model_) {
    case Model::kNone:
      return 0.0;
    case Model::kBernoulli:
      return spec_.p;
    case Model::kGilbertElliott: {
      const double s = spec_.p_good_to_bad + spec_.p_bad_to_good;
      if (s <= 0.0) return spec_.loss_good;  // the chain never leaves the good state
      const double pi_bad = spec_.p_good_to_bad / s;
      return (1.0 - pi_bad) * spec_.loss_good + pi_bad * spec_.loss_bad;
    }
  }
  return 0.0;
}

// ---------------------------------------------------------------------------------------
// Setup

std::size_t queue_capacity(double upper_bound_s, double control_period_s, std::size_t n_pairs,
                           double duplicate) noexcept {
  const double rate_hz = control_period_s > 0.0 ? std::max(1000.0, 1.0 / control_period_s) : 1000.0;
  const double ub = std::isfinite(upper_bound_s) ? std::max(upper_bound_s, 0.0) : 0.0;
  const double per_pair = std::ceil((ub + 0.5) * rate_hz * (1.0 + std::clamp(duplicate, 0.0, 1.0)));
  return static_cast<std::size_t>(per_pair) * std::max<std::size_t>(n_pairs, 1) + 64;
}

ChannelCoreSetup make_channel_setup(const config::Scenario& s,
                                    const std::vector<std::uint32_t>& pairs,
                                    std::int64_t t0_realtime_ns) {
  ChannelCoreSetup setup;
  setup.pairs = pairs;
  setup.synchronized = s.runtime.clock_sync;
  setup.t0_realtime_ns = t0_realtime_ns;
  setup.max_clock_offset = s.runtime.max_clock_offset;
  setup.period = s.control_period;
  const config::DelaySpec* specs[kDirections] = {&s.forward, &s.backward};
  for (std::size_t i = 0; i < kDirections; ++i) {
    DirectionSetup& d = setup.directions[i];
    d.profile = std::shared_ptr<const delay::DelayProfile>(config::make_delay(*specs[i]));
    d.loss = specs[i]->loss;
    d.duplicate = specs[i]->duplicate;
    d.seed = specs[i]->seed;
    d.capacity =
        queue_capacity(d.profile->upper_bound(), s.control_period, pairs.size(), d.duplicate);
  }
  return setup;
}

ChannelCoreSetup make_channel_setup(const std::vector<config::Scenario>& pair_scenarios,
                                    const std::vector<std::uint32_t>& pairs,
                                    std::int64_t t0_realtime_ns) {
  if (pair_scenarios.size() != pairs.size() || pairs.empty())
    throw InputError("channel: one scenario per pair expected");
  ChannelCoreSetup setup = make_channel_setup(pair_scenarios.front(), pairs, t0_realtime_ns);
  for (std::size_t i = 0; i < kDirections; ++i) setup.directions[i].capacity = 0;
  for (const config::Scenario& ps : pair_scenarios) {
    const ChannelCoreSetup one = make_channel_setup(ps, {pairs.front()}, t0_realtime_ns);
    setup.per_pair.push_back(one.directions);
    for (std::size_t i = 0; i < kDirections; ++i)
      setup.directions[i].capacity += one.directions[i].capacity;
  }
  return setup;
}

// ---------------------------------------------------------------------------------------
// ChannelCore

ChannelCore::ChannelCore(const ChannelCoreSetup& setup)
    : pairs_(setup.pairs),
      synchronized_(setup.synchronized),
      t0_realtime_ns_(setup.t0_realtime_ns),
      period_(setup.period) {
  if (pairs_.empty()) throw InputError("channel: no pair to relay");
  if (!(setup.max_clock_offset >= 0.0 && setup.max_clock_offset <= 3600.0))
    throw InputError("channel: max_clock_offset must be in [0, 3600] s");
  if (!(setup.period > 0.0 && std::isfinite(setup.period)))
    throw InputError("channel: the control period must be positive");
  tolerance_ns_ = static_cast<std::int64_t>(std::llround(setup.max_clock_offset * 1e9));
  for (std::size_t i = 0; i < pairs_.size(); ++i)
    for (std::size_t j = i + 1; j < pairs_.size(); ++j)
      if (pairs_[i] == pairs_[j])
        throw InputError("channel: pair " + std::to_string(pairs_[i]) + " given twice");
  for (std::size_t i = 0; i < kDirections; ++i) {
    const DirectionSetup& in = setup.directions[i];
    DirectionState& d = dirs_[i];
    if (!in.profile) throw InputError("channel: no delay profile");
    if (!setup.per_pair.empty() && setup.per_pair.size() != pairs_.size())
      throw InputError("channel: per-pair setup does not match the pairs");
    if (in.capacity == 0 || in.capacity > std::numeric_limits<std::uint32_t>::max())
      throw InputError("channel: queue capacity out of range");
    d.upper_bound = in.profile->upper_bound();
    for (const auto& pp : setup.per_pair) {
      if (!pp[i].profile) throw InputError("channel: no delay profile");
      d.upper_bound = std::max(d.upper_bound, pp[i].profile->upper_bound());
    }
    d.capacity = in.capacity;
    d.slots.assign(in.capacity, transport::WireState{});
    d.free_slots.resize(in.capacity);
    // Pop from the back: slot 0 is handed out first.
    for (std::size_t k = 0; k < in.capacity; ++k)
      d.free_slots[k] = static_cast<std::uint32_t>(in.capacity - 1 - k);
    d.heap.reserve(in.capacity);
  }
  streams_.reserve(pairs_.size() * kDirections);
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    for (std::size_t i = 0; i < kDirections; ++i) {
      const DirectionSetup& in =
          setup.per_pair.empty() ? setup.directions[i] : setup.per_pair[p][i];
      // One random stream per (pair, direction): the losses of a pair do not depend on
      // how its samples interleave with the other pairs'.
      const std::uint64_t stream_id = (static_cast<std::uint64_t>(pairs_[p]) << 1) | i;
      const double ub = in.profile->upper_bound();
      if (!(ub >= 0.0 && ub <= 1e6))
        throw InputError("channel: a delay profile's bound is not in [0, 1e6] s");
      Stream st{in.profile, StreamCounters{}, LossModel(in.loss, in.duplicate, in.seed, stream_id),
                ReleaseErrorHistogram{}, 0, false};
      st.bound_ns = static_cast<std::int64_t>(std::llround(ub * 1e9)) + tolerance_ns_;
      streams_.push_back(std::move(st));
    }
  }
}

int ChannelCore::pair_index(std::uint32_t pair) const noexcept {
  for (std::size_t i = 0; i < pairs_.size(); ++i)
    if (pairs_[i] == pair) return static_cast<int>(i);
  return -1;
}

double ChannelCore::upper_bound(Direction d) const noexcept {
  return dirs_[index_of(d)].upper_bound;
}

bool ChannelCore::enqueue(DirectionState& dir, std::uint32_t stream, const transport::WireState& s,
                          std::int64_t release_ns, double applied_delay_s) noexcept {
  if (dir.free_slots.empty()) return false;
  const std::uint32_t slot = dir.free_slots.back();
  dir.free_slots.pop_back();
  dir.slots[slot] = s;
  // Within the reserved capacity: push_back does not allocate.
  dir.heap.push_back(Entry{release_ns, next_order_++, applied_delay_s, slot, stream});
  std::push_heap(dir.heap.begin(), dir.heap.end(), Later{});
  return true;
}

OfferResult ChannelCore::offer(Direction d, const transport::WireState& s,
                               std::int64_t arrival_realtime_ns) noexcept {
  OfferResult result;
  const int p = pair_index(s.pair);
  if (p < 0) {
    ++ignored_;
    return result;
  }
  result.relayed = true;
  const std::uint32_t si = static_cast<std::uint32_t>(stream_index(static_cast<std::size_t>(p), d));
  Stream& st = streams_[si];
  DirectionState& dir = dirs_[index_of(d)];
  ++st.counters.received;
  count_gaps(st, s, arrival_realtime_ns);

  const LossModel::Outcome fate = st.loss.next();
  if (fate.lost) {
    ++st.counters.lost;
    ++st.counters.dropped;
    return result;
  }

  // The release-time bounds: with a = t_send, r lies in [a, a + bound]; a t_send far from
  // the arrival (or one whose difference does not even fit in 64 bits) is dropped before
  // any arithmetic on it.
  if (synchronized_) {
    std::int64_t lag = 0;  // arrival − t_send
    if (__builtin_sub_overflow(arrival_realtime_ns, s.t_send_ns, &lag) || lag < -tolerance_ns_ ||
        lag > st.bound_ns) {
      ++st.counters.out_of_bounds;
      ++st.counters.dropped;
      return result;
    }
  }

  // The reference time a of the release rule, in run time. Integer ns first: the epoch
  // values are ~1.7e18 and would lose µs in a double.
  const std::int64_t ref_ns = (synchronized_ ? s.t_send_ns : arrival_realtime_ns) - t0_realtime_ns_;
  const double a = static_cast<double>(ref_ns) * 1e-9;
  const delay::Release rel = delay::release_time(*st.profile, a);
  if (!rel.converged) ++st.counters.fallbacks;
  const double wait_s = rel.time - a;  // d(r) when converged, d(a) otherwise
  std::int64_t release_ns =
      ref_ns + (std::isfinite(wait_s) ? static_cast<std::int64_t>(std::llround(wait_s * 1e9)) : 0);
  // FIFO within the stream: with |ḋ| < 1 the rule is monotone and this changes nothing;
  // the fallback a + d(a) is not, and must not reorder a pair's samples.
  if (st.has_release && release_ns < st.last_release_ns) release_ns = st.last_release_ns;
  st.last_release_ns = release_ns;
  st.has_release = true;
  const double applied = static_cast<double>(release_ns - ref_ns) * 1e-9;

  std::int64_t head_before = 0;
  const bool had_head = next_release(head_before);

  const int copies = fate.duplicated ? 2 : 1;
  if (fate.duplicated) ++st.counters.duplicated;
  for (int c = 0; c < copies; ++c) {
    if (enqueue(dir, si, s, release_ns, applied)) {
      ++st.counters.queued;
      ++result.queued;
    } else {
      ++st.counters.overflow;
      ++st.counters.dropped;
    }
  }
  result.earlier_head = result.queued > 0 && (!had_head || release_ns < head_before);
  return result;
}

void ChannelCore::count_gaps(Stream& st, const transport::WireState& s,
                             std::int64_t arrival_realtime_ns) noexcept {
  if (s.session != st.session || st.session == 0) {
    // A new sender session (or the first): the count starts again from its seq.
    st.session = s.session;
    st.last_seq = s.seq;
    st.last_seq_arrival_ns = arrival_realtime_ns;
    return;
  }
  std::int64_t step = 0, elapsed = 0;
  if (__builtin_sub_overflow(s.seq, st.last_seq, &step) || step <= 0) return;  // old, reordered
  if (__builtin_sub_overflow(arrival_realtime_ns, st.last_seq_arrival_ns, &elapsed)) return;
  // The sender cannot have ticked more often than elapsed time and the delay bound allow:
  // a larger jump is forged and counts nothing (nor moves the reference).
  const double max_step =
      (static_cast<double>(std::max<std::int64_t>(elapsed, 0)) + static_cast<double>(st.bound_ns)) *
          1e-9 / period_ +
      1.0;
  if (static_cast<double>(step) > max_step) return;
  st.counters.upstream_lost += static_cast<std::uint64_t>(step - 1);
  st.last_seq = s.seq;
  st.last_seq_arrival_ns = arrival_realtime_ns;
}

bool ChannelCore::next_release(std::int64_t& release_ns) const noexcept {
  bool any = false;
  for (const DirectionState& d : dirs_) {
    if (d.heap.empty()) continue;
    if (!any || d.heap.front().release_ns < release_ns) release_ns = d.heap.front().release_ns;
    any = true;
  }
  return any;
}

bool ChannelCore::pop_due(std::int64_t now_ns, Released& out) noexcept {
  // The earlier head of the two directions; forward first on a tie.
  DirectionState* best = nullptr;
  std::size_t best_index = 0;
  for (std::size_t i = 0; i < kDirections; ++i) {
    DirectionState& d = dirs_[i];
    if (d.heap.empty()) continue;
    if (!best || Later{}(best->heap.front(), d.heap.front())) {
      best = &d;
      best_index = i;
    }
  }
  if (!best || best->heap.front().release_ns > now_ns) return false;
  std::pop_heap(best->heap.begin(), best->heap.end(), Later{});
  const Entry e = best->heap.back();
  best->heap.pop_back();
  out.direction = static_cast<Direction>(best_index);
  out.pair_index = e.stream / kDirections;
  out.release_ns = e.release_ns;
  out.applied_delay_s = e.applied_delay_s;
  out.sample = best->slots[e.slot];
  best->free_slots.push_back(e.slot);  // never beyond capacity: it was taken from there
  StreamCounters& c = streams_[e.stream].counters;
  --c.queued;
  ++c.forwarded;
  c.applied_delay_s = e.applied_delay_s;
  return true;
}

void ChannelCore::record_release_error(const Released& r, std::int64_t error_ns) noexcept {
  streams_[stream_index(r.pair_index, r.direction)].errors.record(error_ns);
}

const StreamCounters& ChannelCore::counters(std::size_t pair_index, Direction d) const noexcept {
  return streams_[stream_index(pair_index, d)].counters;
}

const ReleaseErrorHistogram& ChannelCore::release_errors(std::size_t pair_index,
                                                         Direction d) const noexcept {
  return streams_[stream_index(pair_index, d)].errors;
}

transport::ChannelStatsReport ChannelCore::report(std::size_t pair_index,
                                                  Direction d) const noexcept {
  const Stream& st = streams_[stream_index(pair_index, d)];
  transport::ChannelStatsReport r;
  r.pair = pairs_[pair_index];
  r.direction = static_cast<std::uint8_t>(d);
  r.received = st.counters.received;
  r.forwarded = st.counters.forwarded;
  r.dropped = st.counters.dropped;
  r.duplicated = st.counters.duplicated;
  r.upstream_lost = st.counters.upstream_lost;
  r.queue_depth = st.counters.queued;
  r.applied_delay_s = st.counters.applied_delay_s;
  r.release_error_p50_us = st.errors.percentile_us(0.50);
  r.release_error_p99_us = st.errors.percentile_us(0.99);
  r.release_error_max_us = st.errors.max_us();
  return r;
}

StreamCounters ChannelCore::totals(Direction d) const {
  StreamCounters t;
  for (std::size_t p = 0; p < pairs_.size(); ++p) {
    const StreamCounters& c = counters(p, d);
    t.received += c.received;
    t.forwarded += c.forwarded;
    t.dropped += c.dropped;
    t.lost += c.lost;
    t.overflow += c.overflow;
    t.out_of_bounds += c.out_of_bounds;
    t.upstream_lost += c.upstream_lost;
    t.duplicated += c.duplicated;
    t.fallbacks += c.fallbacks;
    t.queued += c.queued;
    t.applied_delay_s = c.applied_delay_s;  // of the last pair: only meaningful per pair
  }
  return t;
}

ReleaseErrorHistogram ChannelCore::total_release_errors(Direction d) const {
  ReleaseErrorHistogram h;
  for (std::size_t p = 0; p < pairs_.size(); ++p) h.merge(release_errors(p, d));
  return h;
}

}  // namespace teleop::runtime
