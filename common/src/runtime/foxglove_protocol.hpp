#pragma once

// The parts of the Foxglove WebSocket protocol (`foxglove.websocket.v1`) that `teleop view`
// speaks (docs/view.md), free of sockets and clocks so that each is tested alone: the JSON
// messages the server sends (serverInfo, advertise, status), the client's subscribe and
// unsubscribe, the binary messageData frame, and the per-source decimation of a subscription.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace teleop::runtime {

inline constexpr const char* kFoxgloveSubprotocol = "foxglove.websocket.v1";

/// One advertised channel: a DDS topic of the deployment, as `teleop record` names it.
struct FoxgloveChannel {
  std::uint32_t id = 0;     // the channel id of advertise (1, 2, ...)
  std::string topic;        // "/teleop-pair-0/teleop/leader/state", "/teleop/status"
  std::string schema_name;  // "teleop_msgs/msg/StateSample"
  std::string schema;       // the ros2msg definition (msg/teleop_msgs/*.msg)
};

/// {"op":"serverInfo",...}: no optional capability (no clientPublish, no parameters).
std::string server_info_json(const std::string& name, const std::string& session_id);
/// {"op":"advertise","channels":[...]}: encoding "cdr", schemaEncoding "ros2msg".
std::string advertise_json(const std::vector<FoxgloveChannel>& channels);
/// {"op":"status","level":L,"message":M}: 0 info, 1 warning, 2 error.
std::string status_json(int level, const std::string& message);

/// A text message of a client, parsed. Anything but a well-formed subscribe or unsubscribe is
/// kInvalid with the reason (the server answers it with a status message and goes on).
struct ClientRequest {
  enum class Kind { kSubscribe, kUnsubscribe, kInvalid };
  Kind kind = Kind::kInvalid;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscribe;  // (subscription id, channel)
  std::vector<std::uint32_t> unsubscribe;                          // subscription ids
  std::string error;
};
ClientRequest parse_client_request(std::string_view text);

/// The messageData frame: opcode 0x01, uint32 subscription id, uint64 receive time (ns), the
/// payload; little endian. Replaces `out`'s contents (its capacity is reused).
void message_data_frame(std::uint32_t subscription, std::uint64_t receive_time_ns,
                        const std::uint8_t* payload, std::size_t size, std::string& out);

/// Decimation of one subscription: at most rate_hz messages per second of each source of the
/// channel (a source is one sender on the topic: the status topic carries the leader's, the
/// follower's and the channel's reports, and each keeps its own rate). Driven by the samples'
/// receive times, so it is deterministic; bunched deliveries keep the average, after a lull
/// at most two samples go back to back. A rate ≤ 0 admits everything.
class Decimator {
 public:
  explicit Decimator(double rate_hz);
  /// True if the sample of `source` received at t_ns is to be sent.
  bool admit(std::uint64_t source, std::int64_t t_ns);

  /// Sources tracked separately; more share one slot (a flood of new senders cannot grow it).
  static constexpr std::size_t kMaxSources = 64;

 private:
  std::int64_t period_ns_;
  std::vector<std::pair<std::uint64_t, std::int64_t>> due_;  // source, its next send time (ns)
};

}  // namespace teleop::runtime
