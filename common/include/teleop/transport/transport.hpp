#pragma once

// The network as the runtime sees it (system.md, "Layout"; conventions.md, "Layout and
// dependency direction"). No DDS header here: the control code and the batch simulator
// depend only on this interface, the Cyclone DDS implementation sits behind
// make_dds_state_link() in dds_state_link.hpp.

#include <array>
#include <chrono>
#include <cstdint>

namespace teleop::transport {

/// Capacities of the bounded sequences in idl/teleop.idl (StateSample).
inline constexpr int kMaxJoints = 32;
inline constexpr int kMaxForce = 6;

/// Wire values of WireState::role and WireState::mode (idl/teleop.idl).
enum WireRole : std::uint8_t { kWireLeader = 0, kWireFollower = 1 };
enum WireMode : std::uint8_t {
  kWireStarting = 0,
  kWireEngaged = 1,
  kWireSafeHold = 2,
  kWireStopped = 3
};

/// teleop_idl::StateSample with fixed arrays, so filling and reading it never allocates.
/// Only the first n_joints (n_force) entries are sent and meaningful.
struct WireState {
  std::uint32_t pair = 0;                 // teleoperation pair id (the DDS key)
  std::uint8_t role = 0;                  // WireRole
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
  /// covers it (system.md, "Endpoint behaviour under faults").
  virtual void publish(const WireState& s) noexcept = 0;

  /// The newest (highest seq) remote sample of this link's pair received since the last
  /// call; false if none arrived. Older samples received meanwhile are discarded.
  /// Validation (role, DOF, finite values, seq newer than the last accepted) is the
  /// endpoint's job, not the link's.
  virtual bool take_latest(WireState& out) noexcept = 0;

  /// Wait until the writer and the reader have each matched at least one remote
  /// endpoint, or until timeout. Set-up time only: this does block.
  virtual bool wait_matched(std::chrono::milliseconds timeout) = 0;
};

}  // namespace teleop::transport
