#pragma once

// `teleop view`'s receive side (docs/view.md): subscribes to every topic of a deployment, as
// `teleop record` does, and hands each sample, CDR-encoded, to the server thread through a
// bounded queue. The transport's receive threads never wait for the server: a full queue
// drops (and counts) the sample, and a channel no client subscribed to is not even encoded.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "teleop/runtime/foxglove_protocol.hpp"
#include "teleop/runtime/ros2_messages.hpp"
#include "teleop/transport/transport.hpp"
#include "teleop/util/spsc_ring.hpp"

namespace teleop::runtime {

/// A channel of the view: the Foxglove channel and the DDS topic it comes from.
struct FeedChannel {
  FoxgloveChannel foxglove;
  std::string dds_topic;  // "teleop/leader/state"
  std::string partition;  // "teleop-pair-0", "" for the default partition
  bool is_boundary = false;  // a device-boundary topic: `boundary` says which
  BoundaryTopic boundary;
  /// A boundary topic without a reader: why (the bus has no boundary, or the middleware
  /// refused the reader, e.g. DDS Security's permissions); "" when subscribed.
  std::string unavailable;
};

/// The channels of a deployment with `pairs`: each pair's four state topics, then the status
/// and the channel statistics, then each pair's device-boundary topics under ros_namespace
/// (boundary_topics); ids 1, 2, ... in that order. Topics, schema names and schemas are those
/// of `teleop record` (docs/recording.md, "Schemas").
std::vector<FeedChannel> feed_channels(const std::vector<std::uint32_t>& pairs,
                                       const std::string& ros_namespace = "/teleop");

/// One received sample on its way to the server thread.
struct FeedSample {
  std::uint32_t channel = 0;   // FoxgloveChannel::id
  std::uint32_t size = 0;      // bytes of data
  std::uint64_t source = 0;    // the sender within the channel (Decimator's source)
  std::uint64_t log_time = 0;  // receive time, CLOCK_REALTIME ns
  std::uint8_t data[kMaxCdrBytes];
};

struct FeedCounters {
  std::uint64_t received = 0;  // delivered by the transport
  std::uint64_t queued = 0;    // handed to the server thread
  std::uint64_t dropped = 0;   // the queue was full
};

class LiveFeed {
 public:
  /// queue_capacity: samples between the receive threads and the server thread.
  LiveFeed(std::vector<FeedChannel> channels, std::size_t queue_capacity);
  ~LiveFeed();
  LiveFeed(const LiveFeed&) = delete;
  LiveFeed& operator=(const LiveFeed&) = delete;

  /// Subscribes to every channel on `bus` (transport errors propagate, and nothing stays
  /// subscribed). The bus must outlive stop().
  void subscribe(transport::Bus& bus);
  const std::vector<FeedChannel>& channels() const { return channels_; }
  /// Server thread: how many subscriptions a channel has now (0: its samples are skipped).
  void set_subscribers(std::uint32_t channel, int n) noexcept;
  /// Server thread (the queue's one consumer): the oldest sample or nullptr; then pop().
  const FeedSample* front() const noexcept { return queue_.front(); }
  void pop() noexcept { queue_.pop(); }
  /// Ends the subscriptions: no handler runs after this. Idempotent.
  void stop() noexcept;
  FeedCounters counters(std::uint32_t channel) const;

 private:
  struct Counters {
    std::atomic<std::uint64_t> received{0}, queued{0}, dropped{0};
    std::atomic<int> subscribers{0};
  };
  void subscribe_boundary_topics(transport::Bus& bus);
  template <class T>
  void push(std::uint32_t channel, std::uint64_t source, const T& sample,
            std::int64_t log_time) noexcept;

  std::vector<FeedChannel> channels_;
  std::unique_ptr<Counters[]> counters_;
  util::SpscRing<FeedSample> queue_;
  std::mutex push_;  // the transport may run the handlers of several readers at once
  std::vector<std::unique_ptr<transport::Subscription>> subs_;
};

}  // namespace teleop::runtime
