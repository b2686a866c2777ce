#pragma once
// What the DDS Security tests share (issue 13): a valid PKI, and the same PKI spoiled in one
// way per bad-credential case, with the file and the words the message must name.

#include <ctime>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "teleop/security/pki.hpp"

namespace teleop::testing {

struct BadCredential {
  const char* name;
  const char* file;    // the file the message names, relative to the PKI directory
  const char* reason;  // words of the reason
};

inline void PrintTo(const BadCredential& c, std::ostream* os) { *os << c.name; }

inline const std::vector<BadCredential>& bad_credentials() {
  static const std::vector<BadCredential> cases = {
      {"missing_certificate", "leader-0.cert.pem", "missing"},
      {"expired_certificate", "leader-0.cert.pem", "has expired"},
      {"not_yet_valid_certificate", "leader-0.cert.pem", "not valid yet"},
      {"key_does_not_match", "leader-0.key.pem", "does not match the certificate"},
      {"wrong_identity_ca", "leader-0.cert.pem", "not signed by the identity CA"},
      {"edited_permissions", "leader-0.permissions.p7s", "changed after it was signed"},
      {"resigned_permissions", "leader-0.permissions.p7s", "not by the permissions CA"},
      {"permissions_miss_a_topic", "leader-0.permissions.p7s",
       "does not grant what the program needs: subscribe teleop/follower/state/delayed in "
       "partition teleop-pair-0"},
      // Refused as OpenSSH refuses such a key (docs/security.md, "Key hygiene").
      {"key_readable_by_others", "leader-0.key.pem",
       "the private key is accessible by others (mode 0644); refused"},
  };
  return cases;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
inline void spit(const std::filesystem::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s;
}

/// Makes `dir` a PKI for one pair whose leader-0 credentials are spoiled as `name` says;
/// `other` is a second, unrelated PKI (the wrong CA, the foreign signer).
inline void make_bad_pki(const std::string& dir, const std::string& other,
                         const std::string& name) {
  namespace fs = std::filesystem;
  namespace sec = teleop::security;
  sec::init_pki(dir, {});
  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  const fs::path d(dir), o(other);
  const std::string leader = sec::leader_identity(0);
  if (name == "missing_certificate") {
    fs::remove(d / "leader-0.cert.pem");
  } else if (name == "expired_certificate") {
    sec::issue_identity(dir, leader, sec::leader_access(0), now - 10 * 86400, now - 86400);
  } else if (name == "not_yet_valid_certificate") {
    sec::issue_identity(dir, leader, sec::leader_access(0), now + 86400, now + 10 * 86400);
  } else if (name == "key_does_not_match") {
    fs::copy_file(d / "follower-0.key.pem", d / "leader-0.key.pem",
                  fs::copy_options::overwrite_existing);
  } else if (name == "wrong_identity_ca") {
    sec::init_pki(other, {});
    fs::copy_file(o / "identity_ca.pem", d / "identity_ca.pem",
                  fs::copy_options::overwrite_existing);
  } else if (name == "edited_permissions") {
    // Widen the grant in the signed text: every partition instead of the pair's own.
    std::string p7s = slurp(d / "leader-0.permissions.p7s");
    const std::string from = "<partition>teleop-pair-0</partition>";
    p7s.replace(p7s.find(from), from.size(), "<partition>*</partition>");
    spit(d / "leader-0.permissions.p7s", p7s);
  } else if (name == "resigned_permissions") {
    sec::init_pki(other, {});
    spit(d / "leader-0.permissions.p7s",
         sec::smime_sign(slurp(d / "leader-0.permissions.xml"), (o / "permissions_ca.pem").string(),
                         (o / "ca" / "permissions_ca.key.pem").string()));
  } else if (name == "key_readable_by_others") {
    fs::permissions(d / "leader-0.key.pem", fs::perms::owner_read | fs::perms::owner_write |
                                                fs::perms::group_read | fs::perms::others_read);
  } else if (name == "permissions_miss_a_topic") {
    std::vector<sec::TopicAccess> a = sec::leader_access(0);
    a.erase(a.begin() + 1);  // subscribe teleop/follower/state/delayed
    sec::issue_identity(dir, leader, a, now - 60, now + 86400);
  }
}

}  // namespace teleop::testing
