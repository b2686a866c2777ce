#include "teleop/runtime/recorder.hpp"

#include "teleop/transport/dds_error.hpp"

namespace teleop::runtime {

namespace {

std::int64_t realtime_now_ns() noexcept { return ros2_realtime_ns(); }

constexpr const char* kStateTopics[] = {
    transport::kLeaderStateTopic, transport::kFollowerStateTopic, transport::kLeaderDelayedTopic,
    transport::kFollowerDelayedTopic};
constexpr std::size_t kStateTopicCount = sizeof kStateTopics / sizeof kStateTopics[0];

mcap::WriterOptions writer_options(const RecorderOptions& o) {
  mcap::WriterOptions w;
  w.profile = "ros2";
  w.library = "teleop record";
  w.chunk_bytes = o.chunk_bytes;
  return w;
}

}  // namespace

Recorder::Recorder(transport::Bus& bus, const RecorderOptions& options)
    : writer_(std::make_unique<mcap::Writer>(options.out, writer_options(options))),
      queue_(options.queue_capacity) {
  transport::DeviceBus* device = bus.device();  // nullptr: a bus without the boundary
  add_channels(options, device != nullptr);
  thread_ = std::thread([this, period = options.chunk_period] { write_loop(period); });
  try {
    subscribe(bus, device);
  } catch (...) {
    stop();
    throw;
  }
}

Recorder::~Recorder() { stop(); }

void Recorder::add_channels(const RecorderOptions& o, bool with_boundary) {
  const std::uint16_t state =
      writer_->add_schema(kStateSampleType.name, "ros2msg", kStateSampleType.definition);
  const std::uint16_t status =
      writer_->add_schema(kProcessStatusType.name, "ros2msg", kProcessStatusType.definition);
  const std::uint16_t stats =
      writer_->add_schema(kChannelStatsType.name, "ros2msg", kChannelStatsType.definition);
  auto add = [&](std::uint16_t schema, const std::string& dds_topic, const std::string& part) {
    RecordedChannel c;
    c.dds_topic = dds_topic;
    c.partition = part;
    c.topic = "/" + (part.empty() ? "" : part + "/") + dds_topic;
    mcap::Metadata md{{"dds_topic", dds_topic}, {"dds_partition", part}};
    channels_.push_back(c);
    file_ids_.push_back(writer_->add_channel(schema, c.topic, "cdr", md));
    return static_cast<std::uint16_t>(channels_.size());
  };
  for (const std::uint32_t pair : o.pairs)
    for (const char* t : kStateTopics) add(state, t, transport::pair_partition(pair));
  state_count_ = channels_.size();
  status_channel_ = add(status, transport::kStatusTopic, "");
  stats_channel_ = add(stats, transport::kChannelStatsTopic, "");
  boundary_first_ = channels_.size();
  if (with_boundary) boundary_ = boundary_topics(o.pairs, o.ros_namespace);
  for (const BoundaryTopic& b : boundary_) {
    RecordedChannel c;
    c.topic = b.topic;
    c.dds_topic = b.dds_topic;
    c.boundary = true;
    channels_.push_back(c);
    file_ids_.push_back(0);
  }
  counters_ = std::make_unique<Counters[]>(channels_.size());
}

void Recorder::subscribe(transport::Bus& bus, transport::DeviceBus* device) {
  for (std::size_t i = 0; i < state_count_; ++i) {
    const auto id = static_cast<std::uint16_t>(i + 1);
    subs_.push_back(bus.state_reader(channels_[i].dds_topic, channels_[i].partition,
                                     [this, id](const transport::WireState& s) {
                                       enqueue(id, s, s.t_receive_ns, s.t_send_ns);
                                     }));
  }
  subs_.push_back(bus.status_reader([this](const transport::StatusReport& r) {
    const std::int64_t now = realtime_now_ns();
    enqueue(status_channel_, r, now, now);
  }));
  subs_.push_back(bus.stats_reader([this](const transport::ChannelStatsReport& r) {
    const std::int64_t now = realtime_now_ns();
    enqueue(stats_channel_, r, now, now);
  }));
  if (device != nullptr) subscribe_boundary_topics(*device);
}

// A boundary reader the middleware refuses (DDS Security's permissions without the topic)
// costs that topic only: the recording goes on, and the report says why it lacks it.
void Recorder::subscribe_boundary_topics(transport::DeviceBus& device) {
  for (std::size_t i = 0; i < boundary_.size(); ++i) {
    const auto id = static_cast<std::uint16_t>(boundary_first_ + i + 1);
    try {
      subs_.push_back(subscribe_boundary(
          device, boundary_[i], [this, id](const auto& s, std::int64_t log, std::int64_t pub) {
            enqueue(id, s, log, pub);
          }));
    } catch (const transport::DdsError& e) {
      channels_[boundary_first_ + i].unavailable = e.what();
    }
  }
}

// The MCAP channel of a recorder channel, added to the file (with its schema, once) on the
// first message of a boundary topic.
std::uint16_t Recorder::file_channel(std::uint16_t channel) {
  std::uint16_t& id = file_ids_[channel - 1];
  if (id != 0) return id;
  const BoundaryTopic& b = boundary_[channel - 1 - boundary_first_];
  std::uint16_t schema = 0;
  for (const auto& [type, sid] : boundary_schemas_)
    if (type == b.type) schema = sid;
  if (schema == 0) {
    schema = writer_->add_schema(b.type->name, "ros2msg", b.type->definition);
    boundary_schemas_.emplace_back(b.type, schema);
  }
  id = writer_->add_channel(schema, b.topic, "cdr", {{"dds_topic", b.dds_topic}});
  return id;
}

template <class T>
void Recorder::enqueue(std::uint16_t channel, const T& sample, std::int64_t log_time,
                       std::int64_t publish_time) noexcept {
  Counters& c = counters_[channel - 1];
  c.received.fetch_add(1, std::memory_order_relaxed);
  std::lock_guard<std::mutex> lock(push_);
  count_gap(c, sample);
  Slot* slot = stopping_.load(std::memory_order_relaxed) ? nullptr : queue_.begin_push();
  const std::size_t n = slot == nullptr ? 0 : encode_cdr(sample, slot->data, sizeof slot->data);
  if (n == 0) {
    c.dropped.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  slot->channel = channel;
  slot->size = static_cast<std::uint32_t>(n);
  // A time before the epoch (a clock far off) is recorded as 0: MCAP times are unsigned.
  slot->log_time = static_cast<std::uint64_t>(std::max<std::int64_t>(log_time, 0));
  slot->publish_time = static_cast<std::uint64_t>(std::max<std::int64_t>(publish_time, 0));
  queue_.commit();
}

// A state topic has one sender per session (the channel relays each sample with its seq):
// the seqs between the last one received and this one never arrived. A new session (a
// restarted sender) starts over; an older seq (reordered) fills no gap.
void Recorder::count_gap(Counters& c, const transport::WireState& s) noexcept {
  if (s.session != c.session) {
    c.session = s.session;
  } else if (s.seq > c.last_seq + 1) {
    c.missed.fetch_add(static_cast<std::uint64_t>(s.seq - c.last_seq - 1),
                       std::memory_order_relaxed);
  } else if (s.seq <= c.last_seq) {
    return;
  }
  c.last_seq = s.seq;
}

// The writer thread's side; error_ is written only here until the thread has ended.
std::size_t Recorder::drain() {
  std::size_t n = 0;
  for (const Slot* s = queue_.front(); s != nullptr; s = queue_.front(), ++n) {
    Counters& c = counters_[s->channel - 1];
    bool ok = error_.empty();
    if (ok) {
      try {
        const auto seq = static_cast<std::uint32_t>(c.written.load(std::memory_order_relaxed));
        writer_->write_message(file_channel(s->channel), seq, s->log_time, s->publish_time, s->data,
                               s->size);
      } catch (const mcap::McapError& e) {
        std::lock_guard<std::mutex> lock(report_);
        error_ = e.what();
        ok = false;
      }
    }
    (ok ? c.written : c.dropped).fetch_add(1, std::memory_order_relaxed);
    queue_.pop();
  }
  return n;
}

void Recorder::write_loop(std::chrono::milliseconds chunk_period) {
  auto last_chunk = std::chrono::steady_clock::now();
  for (;;) {
    const bool last = stopping_.load(std::memory_order_acquire);  // read before the drain
    const std::size_t n = drain();
    const auto now = std::chrono::steady_clock::now();
    if (now - last_chunk >= chunk_period && error_.empty()) {
      last_chunk = now;
      try {
        writer_->close_chunk();
      } catch (const mcap::McapError& e) {
        std::lock_guard<std::mutex> lock(report_);
        error_ = e.what();
      }
      const mcap::WriterStats& w = writer_->stats();
      messages_.store(w.messages, std::memory_order_relaxed);
      chunks_.store(w.chunks, std::memory_order_relaxed);
      bytes_.store(w.complete_bytes, std::memory_order_relaxed);
    }
    if (last) return;
    if (n == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

void Recorder::stop() noexcept {
  if (stopped_) return;
  stopped_ = true;
  subs_.clear();  // no handler runs after this
  stopping_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(report_);
  if (!error_.empty()) return;  // the file stays as it is, readable up to its last chunk
  try {
    writer_->close();
  } catch (const mcap::McapError& e) {
    error_ = e.what();
  }
  const mcap::WriterStats& w = writer_->stats();
  messages_.store(w.messages);
  chunks_.store(w.chunks);
  bytes_.store(w.complete_bytes);
}

RecorderReport Recorder::report() const {
  RecorderReport r;
  r.channels = channels_;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    r.channels[i].received = counters_[i].received.load(std::memory_order_relaxed);
    r.channels[i].written = counters_[i].written.load(std::memory_order_relaxed);
    r.channels[i].dropped = counters_[i].dropped.load(std::memory_order_relaxed);
    r.channels[i].missed = counters_[i].missed.load(std::memory_order_relaxed);
  }
  r.messages = messages_.load();
  r.chunks = chunks_.load();
  r.bytes = bytes_.load();
  std::lock_guard<std::mutex> lock(report_);
  r.error = error_;
  return r;
}

int Recorder::matched() const {
  int n = 0;
  for (const auto& s : subs_) n += s->matched();
  return n;
}

}  // namespace teleop::runtime
