// The identities of a deployment and what each program may publish and subscribe
// (docs/security.md, "Permissions of each program").
#include <algorithm>
#include <filesystem>
#include <tuple>

#include "teleop/security/pki.hpp"
#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::security {

SecurityError::SecurityError(std::string file, std::string reason)
    : Error(kExitDds, file + ": " + reason),
      file_(std::move(file)),
      reason_(std::move(reason)) {}

std::string leader_identity(std::uint32_t pair) { return "leader-" + std::to_string(pair); }
std::string follower_identity(std::uint32_t pair) { return "follower-" + std::to_string(pair); }
std::string device_identity(const std::string& side, std::uint32_t pair) {
  return "device-" + side + "-" + std::to_string(pair);
}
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

namespace {
// One side's device-boundary topic as DDS names it (no partitions; docs/devices.md, "Topics").
TopicAccess boundary(Access a, const std::string& ns, std::uint32_t pair, const std::string& side,
                     const char* leaf) {
  return {a, transport::ros_to_dds_topic(transport::device_topic(ns, pair, side, leaf)),
          kDefaultPartition};
}

// The endpoint's end of its side's boundary (with `--device external`): it reads the measured
// state (the follower also the wrench) and the operating state, writes the commands and
// joint_states.
void add_endpoint_boundary(std::vector<TopicAccess>& v, std::uint32_t pair, const std::string& side,
                           const std::string& ns) {
  v.push_back(boundary(Access::kSubscribe, ns, pair, side, transport::kMeasuredJs));
  if (side == "follower")
    v.push_back(boundary(Access::kSubscribe, ns, pair, side, transport::kMeasuredCf));
  v.push_back(boundary(Access::kSubscribe, ns, pair, side, transport::kOperatingState));
  v.push_back(boundary(Access::kPublish, ns, pair, side, transport::kServoJf));
  v.push_back(boundary(Access::kPublish, ns, pair, side, transport::kJointStates));
}
}  // namespace

// The leader writes its state and reads the follower's delayed state, in its pair's partition;
// it reports on teleop/status (docs/system.md, "Processes"); and its end of the leader's
// device boundary.
std::vector<TopicAccess> leader_access(std::uint32_t pair, const std::string& ros_namespace) {
  const std::string p = transport::pair_partition(pair);
  std::vector<TopicAccess> v{{Access::kPublish, transport::kLeaderStateTopic, p},
                             {Access::kSubscribe, transport::kFollowerDelayedTopic, p}};
  add_endpoint_boundary(v, pair, "leader", ros_namespace);
  v.push_back({Access::kPublish, transport::kStatusTopic, kDefaultPartition});
  return v;
}

std::vector<TopicAccess> follower_access(std::uint32_t pair, const std::string& ros_namespace) {
  const std::string p = transport::pair_partition(pair);
  std::vector<TopicAccess> v{{Access::kPublish, transport::kFollowerStateTopic, p},
                             {Access::kSubscribe, transport::kLeaderDelayedTopic, p}};
  add_endpoint_boundary(v, pair, "follower", ros_namespace);
  v.push_back({Access::kPublish, transport::kStatusTopic, kDefaultPartition});
  return v;
}

// teleop-device (or a driver with this identity) writes its side's measured state, the
// follower's also the wrench, and the operating state, and reads the effort commands: its own
// rt/ topics and nothing else.
std::vector<TopicAccess> device_access(const std::string& side, std::uint32_t pair,
                                       const std::string& ros_namespace) {
  const std::string& ns = ros_namespace;
  std::vector<TopicAccess> v{boundary(Access::kPublish, ns, pair, side, transport::kMeasuredJs)};
  if (side == "follower")
    v.push_back(boundary(Access::kPublish, ns, pair, side, transport::kMeasuredCf));
  v.push_back(boundary(Access::kPublish, ns, pair, side, transport::kOperatingState));
  v.push_back(boundary(Access::kSubscribe, ns, pair, side, transport::kServoJf));
  return v;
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
std::vector<TopicAccess> recorder_access(const std::vector<std::uint32_t>& pairs,
                                         const std::string& ros_namespace) {
  std::vector<TopicAccess> v;
  for (const std::uint32_t pair : pairs)
    for (const char* t : {transport::kLeaderStateTopic, transport::kFollowerStateTopic,
                          transport::kLeaderDelayedTopic, transport::kFollowerDelayedTopic})
      v.push_back({Access::kSubscribe, t, transport::pair_partition(pair)});
  v.push_back({Access::kSubscribe, transport::kStatusTopic, kDefaultPartition});
  v.push_back({Access::kSubscribe, transport::kChannelStatsTopic, kDefaultPartition});
  // And every device-boundary topic of each pair (docs/recording.md), read only.
  for (const std::uint32_t pair : pairs)
    for (const std::string side : {"leader", "follower"})
      for (const char* leaf : {transport::kMeasuredJs, transport::kMeasuredCf, transport::kServoJf,
                               transport::kOperatingState, transport::kJointStates})
        if (side == "follower" || leaf != transport::kMeasuredCf)
          v.push_back(boundary(Access::kSubscribe, ros_namespace, pair, side, leaf));
  return v;
}

std::vector<TopicAccess> access_of(const std::string& identity, int pairs,
                                   const std::string& device_namespace) {
  std::vector<std::uint32_t> all;
  for (int p = 0; p < pairs; ++p) all.push_back(static_cast<std::uint32_t>(p));
  if (identity == kChannelIdentity) return channel_access(all);
  if (identity == kRecorderIdentity) return recorder_access(all, device_namespace);
  if (identity == kMonitorIdentity) return monitor_access();
  for (const char* role : {"leader-", "follower-", "device-leader-", "device-follower-"}) {
    const std::string r = role;
    if (identity.rfind(r, 0) != 0) continue;
    const std::string n = identity.substr(r.size());
    if (!n.empty() && n.size() <= 7 && n.find_first_not_of("0123456789") == std::string::npos) {
      const auto pair = static_cast<std::uint32_t>(std::stoul(n));
      if (r == "leader-") return leader_access(pair, device_namespace);
      if (r == "follower-") return follower_access(pair, device_namespace);
      return device_access(r == "device-leader-" ? "leader" : "follower", pair, device_namespace);
    }
  }
  throw SecurityError(identity,
                      "not an identity of teleop (leader-N, follower-N, device-leader-N, "
                      "device-follower-N, channel, monitor, recorder)");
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
