#pragma once

// `teleop record`'s engine (docs/recording.md): subscribes to every topic of a deployment
// through a transport::Bus and writes each sample to an MCAP file as a ROS 2 message.
// The transport's receive threads encode a sample (CDR) into a slot of a bounded queue and
// return; one writer thread moves the slots into the file and closes a chunk every
// chunk_period, so a killed recorder loses at most the last period. The device boundary's
// rt/ topics (docs/devices.md) come through the bus's DeviceBus, when it has one; their
// channels are added to the file with their first message, so a run without devices has
// only the endpoints' joint_states.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "teleop/mcap/mcap_writer.hpp"
#include "teleop/runtime/ros2_messages.hpp"
#include "teleop/transport/transport.hpp"
#include "teleop/util/spsc_ring.hpp"

namespace teleop::runtime {

struct RecorderOptions {
  std::string out;                      // the .mcap file
  std::vector<std::uint32_t> pairs{0};  // the pairs whose state topics are recorded
  std::string ros_namespace = "/teleop";  // of the boundary topics (device.namespace)
  std::size_t queue_capacity = 16384;   // samples between the receive threads and the writer
  std::chrono::milliseconds chunk_period{500};
  std::size_t chunk_bytes = 1 << 20;
};

/// One MCAP channel: a DDS topic in one partition.
struct RecordedChannel {
  std::string topic;      // the MCAP topic, "/teleop-pair-0/teleop/leader/state", "/teleop/status"
  std::string dds_topic;  // "teleop/leader/state"
  std::string partition;  // "teleop-pair-0", "" for the default partition
  /// A boundary topic that is not recorded: why (its reader was refused, e.g. by DDS
  /// Security's permissions); "" when it is.
  std::string unavailable;
  bool boundary = false;       // a device-boundary topic (its channel added with a message)
  std::uint64_t received = 0;  // delivered by the transport
  std::uint64_t written = 0;   // handed to the MCAP writer
  std::uint64_t dropped = 0;   // lost: the queue was full (or the file failed)
  /// State topics: seqs of a sender's session that never reached the recorder (gaps between
  /// the ones it received: DDS dropped them for this best-effort reader, or upstream).
  std::uint64_t missed = 0;
};

struct RecorderReport {
  std::vector<RecordedChannel> channels;
  std::uint64_t messages = 0, chunks = 0, bytes = 0;
  std::string error;  // the file failed (disk full, ...): what the writer said; else empty
};

class Recorder {
 public:
  /// Creates the file (throws mcap::McapError naming it), its schemas and channels, the
  /// writer thread and the subscriptions (transport errors propagate).
  Recorder(transport::Bus& bus, const RecorderOptions& options);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Ends the subscriptions, writes what is queued, closes the file with its summary.
  /// Idempotent. Never throws: a failure is in report().error.
  void stop() noexcept;
  /// Counters so far (exact after stop()).
  RecorderReport report() const;
  /// Matched remote writers over all subscriptions.
  int matched() const;

 private:
  struct Slot {
    std::uint16_t channel = 0;
    std::uint32_t size = 0;
    std::uint64_t log_time = 0, publish_time = 0;  // ns
    std::uint8_t data[kMaxCdrBytes];
  };
  struct Counters {
    std::atomic<std::uint64_t> received{0}, written{0}, dropped{0}, missed{0};
    std::uint64_t session = 0;  // the state sender's, under push_
    std::int64_t last_seq = -1;
  };
  void count_gap(Counters& c, const transport::WireState& s) noexcept;
  template <class T>
  void count_gap(Counters&, const T&) noexcept {}
  template <class T>
  void enqueue(std::uint16_t channel, const T& sample, std::int64_t log_time,
               std::int64_t publish_time) noexcept;
  void add_channels(const RecorderOptions& o, bool with_boundary);
  void subscribe(transport::Bus& bus, transport::DeviceBus* device);
  void subscribe_boundary_topics(transport::DeviceBus& device);
  std::uint16_t file_channel(std::uint16_t channel);  // writer thread
  void write_loop(std::chrono::milliseconds chunk_period);
  std::size_t drain();

  std::unique_ptr<mcap::Writer> writer_;
  std::vector<RecordedChannel> channels_;  // Slot::channel = index + 1
  std::vector<std::uint16_t> file_ids_;    // the MCAP channel id of each; 0 = not yet written
  std::vector<BoundaryTopic> boundary_;    // channels_[boundary_first_ + i] is boundary_[i]
  std::size_t state_count_ = 0, boundary_first_ = 0;
  std::vector<std::pair<const Ros2Type*, std::uint16_t>> boundary_schemas_;  // writer thread
  std::unique_ptr<Counters[]> counters_;
  util::SpscRing<Slot> queue_;
  std::mutex push_;  // the transport may call handlers of several readers at once
  std::vector<std::unique_ptr<transport::Subscription>> subs_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
  mutable std::mutex report_;  // error_ and the writer's stats after the thread ends
  std::string error_;
  bool stopped_ = false;
  std::atomic<std::uint64_t> messages_{0}, chunks_{0}, bytes_{0};  // the file's, on disk
  std::uint16_t status_channel_ = 0, stats_channel_ = 0;
};

}  // namespace teleop::runtime
