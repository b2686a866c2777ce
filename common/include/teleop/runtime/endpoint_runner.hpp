#pragma once

// The leader's and the follower's real-time loop (docs/system.md, "Time" and
// "Endpoint behaviour under faults"; issue 3, "Endpoints"): the batch simulator's step code
// (sim::Endpoint) at period h on absolute CLOCK_MONOTONIC deadlines, with the remote state
// arriving over a StateLink instead of an in-memory delay line.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

/// What every real-time loop's run takes from the command line: the endpoints' and
/// teleop-device's (EndpointRunOptions, DeviceRunOptions).
struct LoopRunOptions {
  std::uint32_t pair = 0;
  std::int64_t start_at_ns = 0;  // CLOCK_REALTIME epoch ns of t = 0; 0 = when matched
  double duration = 0.0;         // s of run time: ticks k = 0..round(duration / h)
  std::string out_dir;           // the CSV log and the JSON summary go here
  double match_timeout = 10.0;   // s to wait for the peers (the channel's endpoints, a device)
  bool quiet = false;
  int rt_priority = 80;  // SCHED_FIFO priority of the loop thread, 0 = none
  int rx_priority = 80;  // of Cyclone's receive threads (receive_priority()), 0 = none
  int spin_us = 0;       // wake spin_us early and busy-wait to the deadline
  std::string transport = "cyclonedds";  // the bus's transport, for the logs and the summary
  std::string security_identity;  // the bus's DDS Security identity ("" = none), for the summary
};

/// One endpoint's run: <role>.csv and <role>.json in out_dir.
struct EndpointRunOptions : LoopRunOptions {
  control::Role role = control::Role::kLeader;
  /// When the bus's credentials expire (Unix s; 0 = none) and the file that sets it: a peer
  /// lost after then is the fault credentials_expired (docs/security.md, "Lifetime").
  std::int64_t credentials_not_after_s = 0;
  std::string credentials_file;
};

/// Runs one endpoint until the duration is over or *stop is set: builds its parts
/// (EndpointParts), waits for the channel, runs the loop (EndpointLoop), writes the CSV
/// (every tick, by a writer thread) and the JSON summary. Returns when the run is done or
/// was stopped by a signal. A run that failed throws, after the summary if the loop ran
/// (the message names every fault, one a line; util/error.hpp): transport::DdsError (exit 3)
/// for a DDS set-up failure or no DDS peer to match (naming the topics), RunError (exit 1)
/// for a part that cannot be built, the run over before the peers matched, log or summary
/// I/O, the plant diverged, or a fault (no peer, a duplicate peer, credentials expired, the
/// external device's state lost). Nothing is printed on stderr but progress lines.
void run_endpoint(const config::Scenario& s, const EndpointRunOptions& o,
                  const std::shared_ptr<transport::Bus>& bus, const std::atomic<bool>& stop);

/// The whole program: teleop-leader / teleop-follower's main, on run_main (the command line,
/// every error printed as one line "<program>: <reason>" and mapped to its exit code;
/// src/runtime/program_endpoint.cpp).
int endpoint_main(int argc, char** argv, control::Role role);

}  // namespace teleop::runtime
