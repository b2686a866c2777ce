#pragma once

// The emulated network of teleop-channel without DDS (system.md, "The channel"; the
// design notes are docs/channel.md): per pair and direction a loss model, a release
// scheduler and statistics. Not thread-safe: the program guards one ChannelCore with one
// mutex shared by the DDS receive thread (offer), the release thread (next_release,
// pop_due, record_release_error) and the stats thread (report).
//
// Everything is allocated by the constructor; offer(), pop_due(), record_release_error()
// and report() never allocate and never throw, so they can run on the relay path.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "latency_histogram.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

/// Channel direction; the value is ChannelStatsReport::direction.
enum class Direction : std::uint8_t {
  kForward = 0,  // leader → follower: teleop/leader/state → teleop/leader/state/delayed
  kBackward = 1  // follower → leader: teleop/follower/state → teleop/follower/state/delayed
};
inline constexpr std::size_t kDirections = 2;
inline constexpr std::size_t index_of(Direction d) noexcept { return static_cast<std::size_t>(d); }
const char* direction_name(Direction d) noexcept;  // "forward" | "backward"

/// Loss and duplication of one stream of samples (one pair, one direction), system.md
/// "Configuration additions". Each call of next() consumes exactly three uniform draws of
/// a std::mt19937_64 (chain step, loss, duplication), so the outcome of sample k depends
/// only on the seed, the stream id and k — not on the other streams, nor on whether
/// duplication is on.
class LossModel {
 public:
  struct Outcome {
    bool lost = false;
    bool duplicated = false;  // only ever true for a sample that is not lost
  };

  /// Throws InputError on an unknown model or a probability outside [0, 1]
  /// (configuration time; config::load_scenario already checks both).
  /// stream: mixed into the seed so forward/backward and the pairs draw independently.
  LossModel(const config::LossSpec& loss, double duplicate, std::uint64_t seed,
            std::uint64_t stream);

  /// Decides the fate of the next received sample. Gilbert–Elliott: the loss draw uses
  /// the current state's loss probability, then the two-state Markov chain takes one
  /// step (good → bad with p_good_to_bad, bad → good with p_bad_to_good). The chain
  /// starts in the good state.
  Outcome next() noexcept;
  bool in_bad_state() const noexcept { return bad_; }

  /// Long-run loss probability: p (Bernoulli); π_g·loss_good + π_b·loss_bad with the
  /// stationary π_b = p_gb / (p_gb + p_bg) (Gilbert–Elliott); 0 (none).
  double stationary_loss() const noexcept;

 private:
  enum class Model { kNone, kBernoulli, kGilbertElliott };
  double uniform() noexcept;  // [0, 1) with 53 random bits, identical on every platform

  Model model_ = Model::kNone;
  config::LossSpec spec_;
  double duplicate_ = 0.0;
  bool bad_ = false;
  std::mt19937_64 rng_;
};

// Release errors (actual publish time − scheduled release time): ReleaseErrorHistogram,
// runtime/latency_histogram.hpp (1 µs bins up to 100 ms, nearest-rank percentiles).

/// Counters of one stream (pair, direction). Invariant, at any time:
/// received + duplicated = forwarded + dropped + queued.
struct StreamCounters {
  std::uint64_t received = 0;    // samples of this pair handed to offer()
  std::uint64_t forwarded = 0;   // entries released by pop_due() (duplicate copies included)
  std::uint64_t dropped = 0;     // lost + overflow + out_of_bounds
  std::uint64_t lost = 0;        // dropped by the loss model
  std::uint64_t overflow = 0;    // dropped because the queue was full
  /// Dropped because their release time was outside the delay bounds: t_send further
  /// from the arrival than the profile's bound plus max_clock_offset (a forged or broken
  /// clock). Scheduling them would hold every later sample of the stream back.
  std::uint64_t out_of_bounds = 0;
  /// Seq numbers of a sender's session that never reached the channel (gaps between
  /// consecutive received seqs; implausibly large jumps are not counted).
  std::uint64_t upstream_lost = 0;
  std::uint64_t duplicated = 0;  // extra copies made (each is released or dropped)
  std::uint64_t fallbacks = 0;   // releases computed by the FIFO fallback (|ḋ| ≥ 1)
  std::uint32_t queued = 0;      // entries now waiting in the queue
  double applied_delay_s = 0.0;  // release − reference time of the last released entry
};

/// Configuration of one direction. The core keeps its own clone of the profile.
struct DirectionSetup {
  std::shared_ptr<const delay::DelayProfile> profile;
  config::LossSpec loss;
  double duplicate = 0.0;
  std::uint64_t seed = 1;
  std::size_t capacity = 0;  // queue slots shared by all pairs of this direction
};

struct ChannelCoreSetup {
  std::vector<std::uint32_t> pairs;  // the relayed pair ids (distinct)
  /// Queue capacity per direction; profile, loss, duplicate and seed of every pair unless
  /// per_pair says otherwise.
  std::array<DirectionSetup, kDirections> directions;
  /// Optional, one entry per pair (same order): that pair's own profile and loss model
  /// (teleop-channel --pair-set); the capacity fields are not used.
  std::vector<std::array<DirectionSetup, kDirections>> per_pair;
  /// clock_sync "synchronized": r − d(r) = t_send; "none": r − d(r) = arrival.
  bool synchronized = true;
  /// CLOCK_REALTIME epoch ns of run time t = 0: --start-at, or the channel's start.
  std::int64_t t0_realtime_ns = 0;
  /// runtime.max_clock_offset (s): the tolerance of the release-time bounds.
  double max_clock_offset = 0.1;
  /// The senders' control period h (s): how far a seq can plausibly jump.
  double period = 1e-3;
};

/// Queue slots for one direction: every sample that can be in flight at a send rate of
/// max(1 kHz, 1/control_period) for the profile's upper bound plus 0.5 s of margin (late
/// arrivals, clock offsets), with room for duplicates, times the number of pairs.
std::size_t queue_capacity(double upper_bound_s, double control_period_s, std::size_t n_pairs,
                           double duplicate) noexcept;

/// The setup of a run: profiles from scenario.forward / .backward (config::make_delay),
/// their loss models, runtime.clock_sync, and queue_capacity() per direction.
ChannelCoreSetup make_channel_setup(const config::Scenario& s,
                                    const std::vector<std::uint32_t>& pairs,
                                    std::int64_t t0_realtime_ns);
/// The same with one scenario per pair (pair_scenarios[i] for pairs[i]): each pair gets
/// its own profiles and loss models; runtime settings and period come from the first.
ChannelCoreSetup make_channel_setup(const std::vector<config::Scenario>& pair_scenarios,
                                    const std::vector<std::uint32_t>& pairs,
                                    std::int64_t t0_realtime_ns);

/// A released entry: the sample exactly as it was received, and where it goes.
struct Released {
  Direction direction = Direction::kForward;
  std::size_t pair_index = 0;    // index into the pairs of the setup
  std::int64_t release_ns = 0;   // scheduled release, run time ns
  double applied_delay_s = 0.0;  // release − reference time (t_send or arrival), s
  transport::WireState sample;
};

struct OfferResult {
  bool relayed = false;       // false: the pair is not relayed, nothing was counted
  std::uint8_t queued = 0;    // entries added to the queue (0, 1 or 2 with a duplicate)
  bool earlier_head = false;  // the earliest release of the whole core moved earlier
};

class ChannelCore {
 public:
  /// Throws InputError on an invalid setup (no pairs, duplicate pair ids, no
  /// profile, zero capacity, bad loss spec).
  explicit ChannelCore(const ChannelCoreSetup& setup);

  /// A sample received on direction d at arrival_realtime_ns (CLOCK_REALTIME,
  /// WireState::t_receive_ns). Counts seq gaps, applies loss and duplication, then
  /// schedules the release r of docs/models.md §1 / docs/system.md, "The channel": r − d(r) = a,
  /// with a the run time of s.t_send_ns (synchronized) or of the arrival (none), by
  /// delay::release_time. When that does not converge (|ḋ| ≥ 1) r = a + d(a); in every
  /// case r is at least the last release scheduled for the same stream, so a stream is
  /// never reordered. Ties are released in arrival order. A sample whose t_send lies more
  /// than max_clock_offset after its arrival, or more than the profile's bound plus
  /// max_clock_offset before it, is dropped (out_of_bounds): its release time would be
  /// outside the delay bounds, and through the stream's FIFO order hold back every later
  /// sample.
  OfferResult offer(Direction d, const transport::WireState& s,
                    std::int64_t arrival_realtime_ns) noexcept;

  /// The earliest scheduled release over both directions (run time ns); false if empty.
  bool next_release(std::int64_t& release_ns) const noexcept;

  /// Removes the earliest entry if its release time is ≤ now_ns (run time ns) and copies
  /// it to out; counts it as forwarded. false if nothing is due.
  bool pop_due(std::int64_t now_ns, Released& out) noexcept;

  /// The release error of an entry returned by pop_due: publish time − release_ns (ns).
  void record_release_error(const Released& r, std::int64_t error_ns) noexcept;

  /// The stats topic's report of one stream (percentiles since the start).
  transport::ChannelStatsReport report(std::size_t pair_index, Direction d) const noexcept;
  const StreamCounters& counters(std::size_t pair_index, Direction d) const noexcept;
  const ReleaseErrorHistogram& release_errors(std::size_t pair_index, Direction d) const noexcept;

  /// Sums over the pairs of one direction (allocates: for the end-of-run summary).
  StreamCounters totals(Direction d) const;
  ReleaseErrorHistogram total_release_errors(Direction d) const;

  const std::vector<std::uint32_t>& pairs() const noexcept { return pairs_; }
  /// Index of pair id in pairs(), or -1 (linear search: a channel relays a few pairs).
  int pair_index(std::uint32_t pair) const noexcept;
  std::size_t capacity(Direction d) const noexcept { return dirs_[index_of(d)].capacity; }
  std::size_t queued(Direction d) const noexcept { return dirs_[index_of(d)].heap.size(); }
  double upper_bound(Direction d) const noexcept;
  std::int64_t t0_realtime_ns() const noexcept { return t0_realtime_ns_; }
  /// Samples of pairs that are not relayed (ignored, counted nowhere else).
  std::uint64_t ignored() const noexcept { return ignored_; }

 private:
  struct Entry {
    std::int64_t release_ns;
    std::uint64_t order;  // arrival order over the whole core: FIFO among equal releases
    double applied_delay_s;
    std::uint32_t slot;
    std::uint32_t stream;
  };
  struct Later {  // std heap is a max-heap: "a after b" puts the earliest on top
    bool operator()(const Entry& a, const Entry& b) const noexcept {
      return a.release_ns != b.release_ns ? a.release_ns > b.release_ns : a.order > b.order;
    }
  };
  struct DirectionState {
    double upper_bound = 0.0;  // over the pairs' profiles
    std::size_t capacity = 0;
    std::vector<transport::WireState> slots;  // capacity, preallocated
    std::vector<std::uint32_t> free_slots;    // stack of free slot indices
    std::vector<Entry> heap;                  // reserved to capacity
  };
  struct Stream {
    std::shared_ptr<const delay::DelayProfile> profile;
    StreamCounters counters;
    LossModel loss;
    ReleaseErrorHistogram errors;
    std::int64_t last_release_ns;
    bool has_release = false;
    std::int64_t bound_ns = 0;  // the profile's upper bound + max_clock_offset
    // The last sender session seen, its highest plausible seq and when that arrived.
    std::uint64_t session = 0;
    std::int64_t last_seq = 0;
    std::int64_t last_seq_arrival_ns = 0;
  };

  std::size_t stream_index(std::size_t pair_index, Direction d) const noexcept {
    return pair_index * kDirections + index_of(d);
  }
  bool enqueue(DirectionState& dir, std::uint32_t stream, const transport::WireState& s,
               std::int64_t release_ns, double applied_delay_s) noexcept;
  void count_gaps(Stream& st, const transport::WireState& s,
                  std::int64_t arrival_realtime_ns) noexcept;

  std::vector<std::uint32_t> pairs_;
  bool synchronized_ = true;
  std::int64_t t0_realtime_ns_ = 0;
  std::int64_t tolerance_ns_ = 0;  // max_clock_offset
  double period_ = 1e-3;
  std::array<DirectionState, kDirections> dirs_;
  std::vector<Stream> streams_;  // pair_index * 2 + direction
  std::uint64_t next_order_ = 0;
  std::uint64_t ignored_ = 0;
};

}  // namespace teleop::runtime
