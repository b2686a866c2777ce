#pragma once

// The Cyclone DDS implementation of StateLink. Still no DDS header: the generated IDL
// types and ddsc stay private to the teleop_transport library.

#include <cstdint>
#include <memory>
#include <string>

#include "teleop/transport/bus_options.hpp"
#include "teleop/transport/dds_error.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::transport {

struct DdsOptions {
  int domain_id = 0;            // a run's own domain id (tests: one per test process)
  std::string state_out_topic;  // the own state, e.g. "teleop/leader/state"
  std::string state_in_topic;   // the remote state, e.g. "teleop/follower/state/delayed"
  std::uint32_t pair = 0;       // samples of other pairs are ignored
  int history_depth = 8;        // KEEP_LAST depth of writer and reader (runtime.history_depth)
};

/// A participant on opts.domain_id. The network configuration is Cyclone's own: set
/// CYCLONEDDS_URI before the first call. Throws DdsError.
std::unique_ptr<Bus> make_dds_bus(const BusOptions& opts);

/// Creates a participant on opts.domain_id with a StateSample writer on state_out_topic
/// and reader on state_in_topic. The network configuration is Cyclone's own: set
/// CYCLONEDDS_URI (config/dds/loopback.xml for tests and local runs) before the first
/// call. Throws DdsError if any entity cannot be created or the options are invalid.
std::unique_ptr<StateLink> make_dds_state_link(const DdsOptions& opts);

}  // namespace teleop::transport
