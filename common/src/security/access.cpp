// The identities of a deployment and what each program may publish and subscribe
// (docs/security.md, "Permissions of each program").
#include <algorithm>
#include <filesystem>
#include <tuple>

#include "teleop/security/pki.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::security {

SecurityError::SecurityError(std::string file, std::string reason)
    : Error(kExitDds, file + ": " + reason),
      file_(std::move(file)),
      reason_(std::move(reason)) {}

std::string leader_identity(std::uint32_t pair) { return "leader-" + std::to_string(pair); }
std::string follower_identity(std::uint32_t pair) { return "follower-" + std::to_string(pair); }
std::string subject_of(const std::string& identity) { return "CN=" + identity + ",O=teleop"; }

bool TopicAccess::operator<(const TopicAccess& o) const {
  return std::tie(access, topic, partition) < std::tie(o.access, o.topic, o.partition);
}

std::string TopicAccess::describe() const {
  return std::string(access == Access::kPublish ? "publish " : "subscribe ") + topic +
         (partition.empty() ? " in the default partition" : " in partition " + partition);
}

namespace {
// Status and channel statistics are published in the default partition
// (transport::Bus::status_writer, stats_writer).
const std::string kDefaultPartition;
}  // namespace

// The leader writes its state and reads the follower's delayed state, in its pair's partition;
// it reports on teleop/status (docs/system.md, "Processes").
std::vector<TopicAccess> leader_access(std::uint32_t pair) {
  const std::string p = transport::pair_partition(pair);
  return {{Access::kPublish, transport::kLeaderStateTopic, p},
          {Access::kSubscribe, transport::kFollowerDelayedTopic, p},
          {Access::kPublish, transport::kStatusTopic, kDefaultPartition}};
}

std::vector<TopicAccess> follower_access(std::uint32_t pair) {
  const std::string p = transport::pair_partition(pair);
  return {{Access::kPublish, transport::kFollowerStateTopic, p},
          {Access::kSubscribe, transport::kLeaderDelayedTopic, p},
          {Access::kPublish, transport::kStatusTopic, kDefaultPartition}};
}

// The channel reads both state topics and writes both delayed ones for each pair it serves,
// and publishes its statistics and status (channel_runner.cpp, run_channel).
std::vector<TopicAccess> channel_access(const std::vector<std::uint32_t>& pairs) {
  std::vector<TopicAccess> v;
  for (const std::uint32_t pair : pairs) {
    const std::string p = transport::pair_partition(pair);
    v.push_back({Access::kSubscribe, transport::kLeaderStateTopic, p});
    v.push_back({Access::kSubscribe, transport::kFollowerStateTopic, p});
    v.push_back({Access::kPublish, transport::kLeaderDelayedTopic, p});
    v.push_back({Access::kPublish, transport::kFollowerDelayedTopic, p});
  }
  v.push_back({Access::kPublish, transport::kChannelStatsTopic, kDefaultPartition});
  v.push_back({Access::kPublish, transport::kStatusTopic, kDefaultPartition});
  return v;
}

// `teleop run` watches the programs through teleop/status and nothing else.
std::vector<TopicAccess> monitor_access() {
  return {{Access::kSubscribe, transport::kStatusTopic, kDefaultPartition}};
}

// `teleop record` and `teleop view` read what the programs exchange and report, and may
// write nothing: a recorder's key can neither command an arm nor forge a report.
std::vector<TopicAccess> recorder_access(const std::vector<std::uint32_t>& pairs) {
  std::vector<TopicAccess> v;
  for (const std::uint32_t pair : pairs)
    for (const char* t : {transport::kLeaderStateTopic, transport::kFollowerStateTopic,
                          transport::kLeaderDelayedTopic, transport::kFollowerDelayedTopic})
      v.push_back({Access::kSubscribe, t, transport::pair_partition(pair)});
  v.push_back({Access::kSubscribe, transport::kStatusTopic, kDefaultPartition});
  v.push_back({Access::kSubscribe, transport::kChannelStatsTopic, kDefaultPartition});
  return v;
}

std::vector<TopicAccess> access_of(const std::string& identity, int pairs) {
  std::vector<std::uint32_t> all;
  for (int p = 0; p < pairs; ++p) all.push_back(static_cast<std::uint32_t>(p));
  if (identity == kChannelIdentity) return channel_access(all);
  if (identity == kRecorderIdentity) return recorder_access(all);
  if (identity == kMonitorIdentity) return monitor_access();
  for (const char* role : {"leader-", "follower-"}) {
    const std::string r = role;
    if (identity.rfind(r, 0) != 0) continue;
    const std::string n = identity.substr(r.size());
    if (!n.empty() && n.size() <= 7 && n.find_first_not_of("0123456789") == std::string::npos) {
      const auto pair = static_cast<std::uint32_t>(std::stoul(n));
      return r == "leader-" ? leader_access(pair) : follower_access(pair);
    }
  }
  throw SecurityError(identity,
                      "not an identity of teleop (leader-N, follower-N, channel, monitor, recorder)");
}

IdentityFiles identity_files(const std::string& dir, const std::string& identity) {
  const std::filesystem::path d(dir);
  IdentityFiles f;
  f.identity_ca = (d / "identity_ca.pem").string();
  f.permissions_ca = (d / "permissions_ca.pem").string();
  f.governance = (d / "governance.p7s").string();
  f.identity_certificate = (d / (identity + ".cert.pem")).string();
  f.private_key = (d / (identity + ".key.pem")).string();
  f.permissions = (d / (identity + ".permissions.p7s")).string();
  return f;
}

}  // namespace teleop::security
