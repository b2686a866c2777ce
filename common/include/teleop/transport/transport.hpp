#pragma once

// The network as the runtime sees it (docs/architecture.md; docs/conventions.md,
// "Layout and dependency direction"). No DDS header here: the control code and the batch simulator
// depend only on this interface; the Cyclone DDS implementation sits behind make_dds_bus() in
// dds_state_link.hpp, the Fast DDS one behind make_fastdds_bus(), both chosen by name through
// make_bus() in transport_factory.hpp (docs/transport.md).

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>

namespace teleop::transport {

/// Capacities of the bounded sequences in idl/teleop.idl (StateSample).
inline constexpr int kMaxJoints = 32;
inline constexpr int kMaxForce = 6;

/// The layout of StateSample (idl/teleop.idl): 2 added wire_version, wave, energy (1: the
/// layout before, without a number). A receiver refuses a sample of another number
/// (runtime::RejectReason::kWireVersion, "wire_version" in <role>.json; docs/transport.md).
inline constexpr std::uint16_t kWireVersion = 2;

/// Wire values of WireState::role and WireState::mode (idl/teleop.idl).
enum WireRole : std::uint8_t { kWireLeader = 0, kWireFollower = 1 };
enum WireMode : std::uint8_t {
  kWireStarting = 0,
  kWireEngaged = 1,
  kWireSafeHold = 2,
  kWireStopped = 3
};

/// "starting", "engaged", "safe-hold", "stopped" ("?" for another value): the names of
/// the modes in status lines and summaries.
inline const char* wire_mode_name(std::uint8_t m) noexcept {
  switch (m) {
    case kWireStarting:
      return "starting";
    case kWireEngaged:
      return "engaged";
    case kWireSafeHold:
      return "safe-hold";
    case kWireStopped:
      return "stopped";
    default:
      return "?";
  }
}

/// teleop_idl::StateSample with fixed arrays, so filling and reading it never allocates.
/// Only the first n_joints (n_force) entries are sent and meaningful.
struct WireState {
  std::uint32_t pair = 0;                 // teleoperation pair id (the DDS key)
  /// The sender's StateSample layout (kWireVersion).
  std::uint16_t wire_version = kWireVersion;
  std::uint8_t role = 0;                  // WireRole
  std::uint64_t session = 0;              // sender's random id, fixed for its lifetime
  std::int64_t seq = 0;                   // sender's tick counter, strictly increasing
  std::int64_t t_send_ns = 0;             // sender's CLOCK_REALTIME at publish (ns)
  std::int64_t echo_seq = 0;              // newest remote seq the sender had received
  std::int64_t echo_t_send_ns = 0;        // ... its t_send_ns (remote clock, ns)
  std::int64_t echo_hold_ns = 0;          // ... and how long the sender held it (ns)
  std::uint8_t mode = 0;                  // WireMode
  int n_joints = 0;                       // 0..kMaxJoints
  int n_force = 0;                        // 0..kMaxForce
  std::array<double, kMaxJoints> q{};     // rad
  std::array<double, kMaxJoints> qd{};    // rad/s
  std::array<double, kMaxJoints> tau{};   // N·m
  std::array<double, kMaxForce> force{};  // N
  /// The wave variable per joint (the `wave` controller; zeros from the others).
  std::array<double, kMaxJoints> wave{};
  /// The energy the sender's port put into the channel so far (J; `tdpa`; 0 otherwise).
  double energy = 0.0;
  /// Not on the wire: the receiver's CLOCK_REALTIME when the sample was delivered to its
  /// reader (filled by the transport on reception; 0 for an own sample).
  std::int64_t t_receive_ns = 0;
};

/// Topic names of docs/system.md, "Processes".
inline constexpr const char* kLeaderStateTopic = "teleop/leader/state";
inline constexpr const char* kFollowerStateTopic = "teleop/follower/state";
inline constexpr const char* kLeaderDelayedTopic = "teleop/leader/state/delayed";
inline constexpr const char* kFollowerDelayedTopic = "teleop/follower/state/delayed";
inline constexpr const char* kStatusTopic = "teleop/status";
inline constexpr const char* kChannelStatsTopic = "teleop/channel/stats";

/// The DDS partition of one pair's state topics: "teleop-pair-<pair>". With one partition
/// per pair the traffic grows linearly with the number of pairs sharing a domain (with one
/// partition for all, every endpoint would receive every pair's samples: N² deliveries).
inline std::string pair_partition(std::uint32_t pair) {
  return "teleop-pair-" + std::to_string(pair);
}

/// teleop_idl::ProcessStatus: what every process reports at 10 Hz on teleop/status.
struct StatusReport {
  std::string role;  // "leader", "follower", "channel" (at most 15 chars)
  std::uint32_t pair = 0;
  std::uint8_t mode = 0;          // WireMode
  double run_time_s = 0.0;        // t = now − t0 of the sender
  double coupling = 0.0;          // 0 in safe-hold, ramping to 1 on re-arm, 1 engaged
  double measured_delay_s = 0.0;  // newest measured one-way delay of the remote data (s)
  double tracking_error = 0.0;  // follower: ‖q_l^d − q_f‖; leader: ‖q_l − q_f^d‖ (rad)
  std::uint64_t ticks = 0, overruns = 0, rejected = 0, samples_received = 0, safe_hold_entries = 0;
  std::uint64_t lost = 0;  // endpoints: remote seq numbers never accepted (gaps)
  std::uint8_t fault = 0;  // 0 none, 1 duplicate peer, 2 peer never heard
};

/// teleop_idl::ChannelStats: what teleop-channel did, per pair and direction.
struct ChannelStatsReport {
  std::uint32_t pair = 0;
  std::uint8_t direction = 0;  // 0 forward (leader → follower), 1 backward
  std::uint64_t received = 0, forwarded = 0, dropped = 0, duplicated = 0;
  std::uint64_t upstream_lost = 0;  // seq numbers that never reached the channel
  std::uint32_t queue_depth = 0;
  double applied_delay_s = 0.0;
  double release_error_p50_us = 0.0, release_error_p99_us = 0.0, release_error_max_us = 0.0;
};

/// Writes state samples of any pair on one topic (best effort, KEEP_LAST history_depth).
class StateWriter {
 public:
  virtual ~StateWriter() = default;
  /// Never blocks, never throws, allocates nothing: may run in a tick or a release thread.
  /// Returns false if the middleware refused the sample (it was not sent); the callers
  /// count these (`publish_failures` in <role>.json and channel.json).
  virtual bool publish(const WireState& s) noexcept = 0;
  /// Matched remote readers now.
  virtual int matched() const = 0;
};

/// Called on the transport's receive thread for every valid sample, of every pair, with
/// WireState::t_receive_ns set. Must be quick and must not block for long: it delays
/// every other sample of the participant.
using StateHandler = std::function<void(const WireState&)>;
using StatusHandler = std::function<void(const StatusReport&)>;
using StatsHandler = std::function<void(const ChannelStatsReport&)>;

/// A reader that delivers through its handler; destroying it stops the calls (after the
/// one in progress, if any, returns).
class Subscription {
 public:
  virtual ~Subscription() = default;
  /// Matched remote writers now.
  virtual int matched() const = 0;
  /// Samples the transport received and dropped because a sequence was longer than its IDL
  /// bound (Fast DDS does not enforce bounds; Cyclone drops such samples before any reader
  /// code sees them, so its readers report 0).
  virtual std::uint64_t malformed() const noexcept { return 0; }
  /// Samples of a key other than the reader's pair (pair_state_reader), dropped by the
  /// middleware before they became an instance (docs/transport.md, "Floods").
  virtual std::uint64_t foreign_keys() const noexcept { return 0; }
  /// Samples the middleware rejected at the reader's resource limits (instances, samples).
  virtual std::uint64_t over_limits() const noexcept { return 0; }
};

/// Low-rate reliable writers (status at 10 Hz, channel stats at 10 Hz). publish() never
/// throws; it returns false if the middleware refused the report (the callers count these:
/// `report_failures` in the JSON summaries).
class StatusWriter {
 public:
  virtual ~StatusWriter() = default;
  virtual bool publish(const StatusReport& s) noexcept = 0;
};
class StatsWriter {
 public:
  virtual ~StatsWriter() = default;
  virtual bool publish(const ChannelStatsReport& s) noexcept = 0;
};

class DeviceBus;  // device_link.hpp

/// One DDS participant on one domain and the factory of its readers and writers
/// (make_dds_bus() in dds_state_link.hpp). Set-up calls throw on failure; the entities
/// they return must not outlive the bus.
class Bus {
 public:
  virtual ~Bus() = default;
  /// partition: the DDS partition of the writer/reader ("" = the default partition).
  /// Writers and readers match only within one partition: each pair uses its own
  /// (pair_partition), so an endpoint never receives the other pairs' samples.
  virtual std::unique_ptr<StateWriter> state_writer(const std::string& topic,
                                                    const std::string& partition) = 0;
  virtual std::unique_ptr<Subscription> state_reader(const std::string& topic,
                                                     const std::string& partition,
                                                     StateHandler on_sample) = 0;
  /// A state reader of one pair only: samples of any other key are dropped before they
  /// cost an instance and counted (Subscription::foreign_keys), so a participant
  /// publishing ever new keys cannot grow the reader (docs/transport.md, "Floods"). A bus
  /// that cannot filter returns state_reader(); the callers still ignore other pairs.
  virtual std::unique_ptr<Subscription> pair_state_reader(const std::string& topic,
                                                          const std::string& partition,
                                                          std::uint32_t pair,
                                                          StateHandler on_sample) {
    (void)pair;
    return state_reader(topic, partition, std::move(on_sample));
  }
  virtual std::unique_ptr<StatusWriter> status_writer() = 0;                 // kStatusTopic
  virtual std::unique_ptr<Subscription> status_reader(StatusHandler h) = 0;  // kStatusTopic
  virtual std::unique_ptr<StatsWriter> stats_writer() = 0;                   // kChannelStatsTopic
  virtual std::unique_ptr<Subscription> stats_reader(StatsHandler h) = 0;    // kChannelStatsTopic
  /// The device boundary's topics on this participant (device_link.hpp), or null for a bus
  /// without them.
  virtual DeviceBus* device() noexcept { return nullptr; }
};

/// One side's state link: publishes the own state, takes the remote one.
/// publish() and take_latest() never block, allocate nothing in steady state and never
/// throw, so they may run inside a control tick. publish() and take_latest() may be
/// called from two different threads; each of them from one thread only.
class StateLink {
 public:
  virtual ~StateLink() = default;
  StateLink() = default;
  StateLink(const StateLink&) = delete;
  StateLink& operator=(const StateLink&) = delete;

  /// Send the own state. n_joints / n_force beyond the capacities are clamped. Delivery
  /// is best effort: a lost sample is the network's loss, the endpoint's zero-order hold
  /// covers it (docs/system.md, "Endpoint behaviour under faults"). Returns false if the
  /// sample could not be handed to the middleware (StateWriter::publish).
  virtual bool publish(const WireState& s) noexcept = 0;

  /// The newest (highest seq) remote sample of this link's pair received since the last
  /// call, with t_receive_ns; false if none arrived. Older samples received meanwhile are
  /// discarded (`received` counts every sample of the pair delivered since the start).
  /// Validation (role, DOF, finite values, seq newer than the last accepted) is the
  /// endpoint's job, not the link's.
  virtual bool take_latest(WireState& out) noexcept = 0;

  /// Wait until the writer and the reader have each matched at least one remote
  /// endpoint, or until timeout. Set-up time only: this does block.
  virtual bool wait_matched(std::chrono::milliseconds timeout) = 0;

  /// The oldest sample of this link's pair not yet taken, with t_receive_ns; false when
  /// none is waiting. The endpoint validates each one (take_latest would let one bad
  /// sample with a high seq hide the good ones).
  virtual bool take_next(WireState& out) noexcept = 0;

  /// Samples of this link's pair delivered by the transport since it was created.
  virtual std::uint64_t received() const noexcept = 0;
  /// Samples of other pairs seen (and ignored) on the same topic.
  virtual std::uint64_t other_pair() const noexcept = 0;
  /// Samples lost because the mailbox between the transport and the tick was full.
  virtual std::uint64_t overflowed() const noexcept = 0;
  /// Samples the transport dropped as over its IDL bounds (Subscription::malformed()).
  virtual std::uint64_t malformed() const noexcept = 0;
  /// Samples of other keys the transport dropped before delivery (Subscription::foreign_keys).
  virtual std::uint64_t foreign_keys() const noexcept = 0;
  /// Samples the transport rejected at its resource limits (Subscription::over_limits).
  virtual std::uint64_t over_limits() const noexcept = 0;
};

/// The endpoint's StateLink over any Bus, in the pair's partition: a writer on out_topic, and a
/// reader on in_topic whose handler puts this pair's samples into a lock-free mailbox that
/// take_latest() drains. The link keeps the bus alive.
std::unique_ptr<StateLink> make_state_link(std::shared_ptr<Bus> bus, const std::string& out_topic,
                                           const std::string& in_topic, std::uint32_t pair);

}  // namespace teleop::transport
