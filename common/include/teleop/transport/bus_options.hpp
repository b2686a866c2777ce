#pragma once

// What a participant is made from, whichever transport makes it (transport_factory.hpp's
// make_bus, dds_state_link.hpp's make_dds_bus). No DDS header here.

#include <string>

namespace teleop::transport {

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

}  // namespace teleop::transport
