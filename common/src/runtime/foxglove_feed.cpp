#include "teleop/runtime/foxglove_feed.hpp"

#include <string_view>

#include "teleop/transport/dds_error.hpp"

namespace teleop::runtime {

namespace {

// CLOCK_REALTIME, the clock of WireState::t_receive_ns.
std::int64_t realtime_ns() noexcept { return ros2_realtime_ns(); }

/// FNV-1a of a role name: the status topic's senders told apart without allocating.
std::uint64_t role_hash(std::string_view role) noexcept {
  std::uint32_t h = 2166136261u;
  for (const char c : role) h = (h ^ static_cast<std::uint8_t>(c)) * 16777619u;
  return h;
}

std::uint64_t source_key(std::uint32_t pair, std::uint64_t low) noexcept {
  return (std::uint64_t{pair} << 32) | (low & 0xffffffffu);
}

FeedChannel channel(std::uint32_t id, const Ros2Type& type, const std::string& dds_topic,
                    const std::string& partition) {
  FeedChannel c;
  c.foxglove.id = id;
  c.foxglove.topic = "/" + (partition.empty() ? "" : partition + "/") + dds_topic;
  c.foxglove.schema_name = type.name;
  c.foxglove.schema = type.definition;
  c.dds_topic = dds_topic;
  c.partition = partition;
  return c;
}

}  // namespace

std::vector<FeedChannel> feed_channels(const std::vector<std::uint32_t>& pairs,
                                       const std::string& ros_namespace) {
  std::vector<FeedChannel> v;
  auto next_id = [&v] { return static_cast<std::uint32_t>(v.size() + 1); };
  for (const std::uint32_t pair : pairs)
    for (const char* t : {transport::kLeaderStateTopic, transport::kFollowerStateTopic,
                          transport::kLeaderDelayedTopic, transport::kFollowerDelayedTopic})
      v.push_back(channel(next_id(), kStateSampleType, t, transport::pair_partition(pair)));
  v.push_back(channel(next_id(), kProcessStatusType, transport::kStatusTopic, ""));
  v.push_back(channel(next_id(), kChannelStatsType, transport::kChannelStatsTopic, ""));
  for (const BoundaryTopic& b : boundary_topics(pairs, ros_namespace)) {
    FeedChannel c = channel(next_id(), *b.type, b.dds_topic, "");
    c.foxglove.topic = b.topic;  // the ROS 2 name, as in the recordings
    c.is_boundary = true;
    c.boundary = b;
    v.push_back(std::move(c));
  }
  return v;
}

LiveFeed::LiveFeed(std::vector<FeedChannel> channels, std::size_t queue_capacity)
    : channels_(std::move(channels)),
      counters_(std::make_unique<Counters[]>(channels_.size())),
      queue_(queue_capacity) {}

void LiveFeed::subscribe(transport::Bus& bus) {
  try {
    for (const FeedChannel& c : channels_) {
      const std::uint32_t id = c.foxglove.id;
      if (c.is_boundary) continue;  // subscribe_boundary_topics
      if (c.dds_topic == transport::kStatusTopic) {
        subs_.push_back(bus.status_reader([this, id](const transport::StatusReport& r) {
          push(id, source_key(r.pair, role_hash(r.role)), r, realtime_ns());
        }));
      } else if (c.dds_topic == transport::kChannelStatsTopic) {
        subs_.push_back(bus.stats_reader([this, id](const transport::ChannelStatsReport& r) {
          push(id, source_key(r.pair, r.direction), r, realtime_ns());
        }));
      } else {
        subs_.push_back(bus.state_reader(
            c.dds_topic, c.partition,
            [this, id](const transport::WireState& s) { push(id, 0, s, s.t_receive_ns); }));
      }
    }
  } catch (...) {
    stop();
    throw;
  }
  subscribe_boundary_topics(bus);
}

// Each boundary topic has one writer (one device or endpoint per pair and side): source 0.
// A refused reader (or a bus without the boundary) costs that channel only.
void LiveFeed::subscribe_boundary_topics(transport::Bus& bus) {
  transport::DeviceBus* device = bus.device();
  for (FeedChannel& c : channels_) {
    if (!c.is_boundary) continue;
    if (device == nullptr) {
      c.unavailable = "this transport has no device boundary topics";
      continue;
    }
    const std::uint32_t id = c.foxglove.id;
    try {
      subs_.push_back(subscribe_boundary(
          *device, c.boundary,
          [this, id](const auto& s, std::int64_t log, std::int64_t) { push(id, 0, s, log); }));
    } catch (const transport::DdsError& e) {
      c.unavailable = e.what();
    }
  }
}

LiveFeed::~LiveFeed() { stop(); }

void LiveFeed::stop() noexcept { subs_.clear(); }

void LiveFeed::set_subscribers(std::uint32_t channel, int n) noexcept {
  if (channel >= 1 && channel <= channels_.size())
    counters_[channel - 1].subscribers.store(n, std::memory_order_relaxed);
}

FeedCounters LiveFeed::counters(std::uint32_t channel) const {
  const Counters& c = counters_[channel - 1];
  return {c.received.load(std::memory_order_relaxed), c.queued.load(std::memory_order_relaxed),
          c.dropped.load(std::memory_order_relaxed)};
}

template <class T>
void LiveFeed::push(std::uint32_t channel, std::uint64_t source, const T& sample,
                    std::int64_t log_time) noexcept {
  Counters& c = counters_[channel - 1];
  c.received.fetch_add(1, std::memory_order_relaxed);
  if (c.subscribers.load(std::memory_order_relaxed) == 0) return;
  // Held for one encode (≤ 1 KiB), never while a client is served: the server thread only
  // pops, which takes no lock.
  std::lock_guard<std::mutex> lock(push_);
  FeedSample* slot = queue_.begin_push();
  const std::size_t n = slot == nullptr ? 0 : encode_cdr(sample, slot->data, sizeof slot->data);
  if (n == 0) {
    c.dropped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  slot->channel = channel;
  slot->size = static_cast<std::uint32_t>(n);
  slot->source = source;
  slot->log_time = static_cast<std::uint64_t>(std::max<std::int64_t>(log_time, 0));
  queue_.commit();
  c.queued.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace teleop::runtime
