#pragma once

// DDS Security for the three programs (docs/security.md): the identities of a deployment,
// what each may publish and subscribe, the files of a PKI directory, making one
// (`teleop pki init`) and checking one (`teleop pki check`, and every program before it
// creates its participant). OpenSSL's libcrypto does the cryptography; nothing here is
// hand-written crypto. No DDS header: the transport takes the file names only.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/util/error.hpp"

namespace teleop::security {

/// A credential problem, in plain words, naming the file (docs/security.md, "Errors").
/// what() is "<file>: <reason>". A DDS set-up failure: exit 3 (util/error.hpp); `teleop pki`,
/// whose whole job the credentials are, exits 1 on it.
class SecurityError : public Error {
 public:
  SecurityError(std::string file, std::string reason);
  const std::string& file() const noexcept { return file_; }
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string file_, reason_;
};

/// Identity names: "leader-<pair>", "follower-<pair>", "channel", "monitor" (the status
/// reader of `teleop run`) and "recorder" (`teleop record` and `teleop view`: reads every
/// topic, writes none). The certificate subject of identity N is "CN=N,O=teleop".
std::string leader_identity(std::uint32_t pair);
std::string follower_identity(std::uint32_t pair);
/// teleop-device's (or a driver's) identity for one side's device: "device-<side>-<pair>",
/// side "leader" or "follower" (docs/security.md, "Permissions of each program").
std::string device_identity(const std::string& side, std::uint32_t pair);
inline constexpr const char* kChannelIdentity = "channel";
inline constexpr const char* kMonitorIdentity = "monitor";
inline constexpr const char* kRecorderIdentity = "recorder";
std::string subject_of(const std::string& identity);

enum class Access { kPublish, kSubscribe };

/// One topic a program writes or reads, in one partition ("" = the default partition, where
/// teleop/status and teleop/channel/stats live).
struct TopicAccess {
  Access access = Access::kPublish;
  std::string topic;
  std::string partition;
  bool operator==(const TopicAccess& o) const {
    return access == o.access && topic == o.topic && partition == o.partition;
  }
  bool operator<(const TopicAccess& o) const;
  /// "publish teleop/leader/state in partition teleop-pair-0" (or "in the default partition").
  std::string describe() const;
};

/// The ROS 2 namespace of the device boundary (device.namespace's default; docs/devices.md,
/// "Topics"): the permissions name the boundary's topics under the namespace they are issued
/// for (PkiOptions::device_namespace).
inline const std::string kDefaultDeviceNamespace = "/teleop";
/// Exactly the topics and partitions each program uses (transport/transport.hpp's names;
/// docs/security.md, "Permissions of each program"). The endpoints' include the other end of
/// their side's device boundary under ros_namespace.
std::vector<TopicAccess> leader_access(std::uint32_t pair,
                                       const std::string& ros_namespace = kDefaultDeviceNamespace);
std::vector<TopicAccess> follower_access(
    std::uint32_t pair, const std::string& ros_namespace = kDefaultDeviceNamespace);
std::vector<TopicAccess> channel_access(const std::vector<std::uint32_t>& pairs);
/// One side's device: publish rt/<ns>/pair<N>/<side>/measured_js, (follower) measured_cf and
/// operating_state, subscribe servo_jf; nothing else.
std::vector<TopicAccess> device_access(const std::string& side, std::uint32_t pair,
                                       const std::string& ros_namespace = kDefaultDeviceNamespace);
std::vector<TopicAccess> monitor_access();
/// Subscribe to both state topics and both delayed ones of each pair, to teleop/status and to
/// teleop/channel/stats, and to every boundary topic of each pair under ros_namespace; publish
/// nothing (docs/recording.md, "With DDS Security").
std::vector<TopicAccess> recorder_access(const std::vector<std::uint32_t>& pairs,
                                         const std::string& ros_namespace = kDefaultDeviceNamespace);

/// The files one participant needs, all in one directory (docs/security.md, "Files"):
///   identity_ca.pem  permissions_ca.pem  governance.p7s                 (shared, public)
///   <id>.cert.pem  <id>.key.pem  <id>.permissions.p7s                  (the identity's own)
struct IdentityFiles {
  std::string identity_ca, identity_certificate, private_key;
  std::string permissions_ca, governance, permissions;
};
IdentityFiles identity_files(const std::string& dir, const std::string& identity);

/// Protection of the state samples' payload in the governance document. kEncrypt is the
/// policy of docs/security.md; kSign exists to measure what encryption costs.
enum class DataProtection { kSign, kEncrypt };

struct PkiOptions {
  int pairs = 1;      // leader-0..pairs-1, follower-0..pairs-1
  double days = 365;  // validity of the identity certificates and permissions
  /// > 0: the identities' validity in seconds instead of `days` (tests of a certificate that
  /// expires during a run; `teleop pki init --valid-seconds`).
  std::int64_t valid_seconds = 0;
  double ca_days = 3650;    // validity of the two CAs
  std::int64_t now_s = -1;  // "now" (Unix s), -1 = the clock; certificates start 1 min before
  DataProtection data = DataProtection::kEncrypt;
  int domain_min = 0, domain_max = 230;  // domain ids the documents apply to
  /// The device boundary's ROS 2 namespace the endpoints' and devices' permissions name (a
  /// valid one: config's valid_ros_namespace; `teleop pki init --device-namespace`). Kept in
  /// DIR/device_namespace for pki check and renew.
  std::string device_namespace = kDefaultDeviceNamespace;
};

/// Writes a complete PKI into dir (created if needed; existing files are replaced): the two
/// CAs (keys under dir/ca/), the signed governance, and per identity its key, certificate and
/// signed permissions. Returns the identity names. Throws SecurityError. Every file is created
/// with its final mode (keys 0600, the rest 0644, whatever the umask), dir and dir/ca are 0700.
std::vector<std::string> init_pki(const std::string& dir, const PkiOptions& o);

/// Issues (or re-issues) one identity in an existing PKI dir with the given validity window
/// (Unix s) and permissions, signed by the CAs in dir/ca/. For rotation and for tests.
void issue_identity(const std::string& dir, const std::string& identity,
                    const std::vector<TopicAccess>& access, std::int64_t not_before_s,
                    std::int64_t not_after_s, int domain_min = 0, int domain_max = 230);

/// `teleop pki renew`: a new key, certificate and permissions for one identity of the PKI in
/// dir (the same CAs, the same grant as pki init gives it), valid `days` from now (-1: the
/// clock). The other machines need nothing new. Throws SecurityError.
void renew_identity(const std::string& dir, const std::string& identity, double days,
                    std::int64_t now_s = -1);

/// `teleop pki export`: the six files one machine needs (identity_files) copied into out (made
/// 0700), the key 0600 from its first byte, no other key. Throws SecurityError.
void export_identity(const std::string& dir, const std::string& identity, const std::string& out);

/// The governance and permissions documents as pki init writes them (unsigned XML).
std::string governance_xml(DataProtection data, int domain_min, int domain_max);
std::string permissions_xml(const std::string& identity, const std::vector<TopicAccess>& access,
                            std::int64_t not_before_s, std::int64_t not_after_s, int domain_min,
                            int domain_max);

/// Signs `content` as S/MIME (text, detached, the form `openssl smime -sign -text` writes and
/// the DDS Security access control plugin reads) with the CA certificate and key files.
std::string smime_sign(const std::string& content, const std::string& ca_cert_file,
                       const std::string& ca_key_file);

struct CheckOptions {
  int domain = -1;          // the domain id the participant joins; -1: not checked
  bool exact = false;       // the permissions must grant nothing beyond `needed`
  std::int64_t now_s = -1;  // -1 = the clock
};

/// When a participant's credentials stop being valid: the earliest of the identity CA's, the
/// certificate's and the permissions CA's notAfter and the grant's <not_after> (Unix s), and the
/// file that sets it. The plugins end the participant's matches then (docs/security.md).
struct Expiry {
  std::int64_t not_after_s = 0;
  std::string file;
};

/// Everything the middleware would check, checked first and reported in plain words: the
/// files exist; the private key and the directories are not open to other users (the key
/// neither readable nor writable by group or others, no directory writable by them:
/// docs/security.md, "Key hygiene"); the identity certificate chains to the identity CA and is
/// inside its validity window; the private key matches it; the governance and permissions are
/// S/MIME signed by the permissions CA and unchanged; the permissions hold a grant for the
/// certificate's subject that is valid now, covers the domain and allows every entry of
/// `needed` (and, with exact, nothing else). Throws SecurityError naming the file and the
/// reason; returns when the credentials expire.
Expiry check_identity(const IdentityFiles& f, const std::string& identity,
                      const std::vector<TopicAccess>& needed, const CheckOptions& o = {});

/// "" if e outlasts until_s (Unix s); else a warning naming the file, when it expires and how
/// long after now_s (-1: the clock) that is, for `what` ("the run", "the next day").
std::string expiry_warning(const Expiry& e, double until_s, const std::string& what,
                           std::int64_t now_s = -1);

/// What `needed` is for identity `name` in a deployment of `pairs` pairs (the channel serves
/// all of them) whose device boundary is under device_namespace; throws SecurityError for a
/// name that is not an identity of teleop.
std::vector<TopicAccess> access_of(const std::string& identity, int pairs,
                                   const std::string& device_namespace = kDefaultDeviceNamespace);

/// The device namespace the PKI in dir was issued for: DIR/device_namespace as init_pki wrote
/// it, kDefaultDeviceNamespace for a PKI without that file (made before it existed).
std::string pki_device_namespace(const std::string& dir);

/// `teleop pki check DIR`: every identity in dir (any of its files) checked exactly, the CA
/// keys and the directories as check_identity checks an identity's, and the governance
/// checked against docs/security.md's policy. Returns one line per problem (empty: all good);
/// `checked` receives the identities looked at; `warnings`, if given, a line per file that is
/// valid now but expires within warn_within_s.
std::vector<std::string> check_pki(const std::string& dir, std::vector<std::string>& checked,
                                   std::int64_t now_s = -1,
                                   std::vector<std::string>* warnings = nullptr,
                                   std::int64_t warn_within_s = 86400);

}  // namespace teleop::security
