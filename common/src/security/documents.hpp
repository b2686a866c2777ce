#pragma once

// The governance and permissions documents (OMG DDS Security 1.1 §9.4.1): what a signed
// document says, read the way Cyclone DDS's access control plugin reads it, so that a
// problem is found and named before the middleware meets it.

#include <cstdint>
#include <string>
#include <vector>

#include "teleop/security/pki.hpp"

namespace teleop::security::detail {

/// "YYYY-MM-DDThh:mm:ssZ" (UTC), the form of <not_before>/<not_after>.
std::string xml_time(std::int64_t unix_s);
/// Parses that form (also with an offset ±hh:mm or without a zone, taken as UTC); false if
/// malformed.
bool parse_xml_time(const std::string& t, std::int64_t& unix_s);

/// Why the permissions document does not give `subject` what it needs ("" if it does): no
/// grant for the subject, a grant outside its validity window, a domain not covered, an
/// entry of `needed` not allowed, or (exact) an entry allowed beyond `needed`. not_after, if
/// given, receives the grant's <not_after> (Unix s) once it is known.
std::string permissions_problem(const std::string& xml, const std::string& subject,
                                const std::vector<TopicAccess>& needed, int domain, bool exact,
                                std::int64_t now_s, std::int64_t* not_after = nullptr);

/// Why the governance document does not apply ("" if it does): malformed, or no domain rule
/// for `domain` (-1: not checked). With policy, also what docs/security.md requires.
std::string governance_problem(const std::string& xml, int domain, bool policy);

}  // namespace teleop::security::detail
