#pragma once

// The Cyclone DDS implementation of StateLink. Still no DDS header: the generated IDL
// types and ddsc stay private to the teleop_transport library.

#include <cstdint>
#include <memory>
#include <string>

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

/// The DDS Security files of a participant (docs/security.md, "Files"): set as the
/// participant's dds.sec.* QoS properties, which take precedence over a Security section in
/// CYCLONEDDS_URI. All empty: no security. Check them first (security::check_identity):
/// Cyclone's own refusal is a bare "cannot create participant".
struct DdsSecurityFiles {
  std::string identity_ca, identity_certificate, private_key;
  std::string permissions_ca, governance, permissions;
  bool enabled() const { return !identity_certificate.empty(); }
};

struct BusOptions {
  // A constructor rather than an aggregate: {domain, depth} stays the short form, and the
  // security files are set afterwards when wanted.
  BusOptions(int domain = 0, int depth = 8) : domain_id(domain), history_depth(depth) {}
  int domain_id;
  int history_depth;  // KEEP_LAST depth of the state topics (runtime.history_depth)
  DdsSecurityFiles security;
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
