// StateLink over the Bus interface: DDS-free, so it would work over any transport.

#include <atomic>
#include <thread>

#include "teleop/transport/transport.hpp"
#include "teleop/util/spsc_ring.hpp"

namespace teleop::transport {
namespace {

// Samples the mailbox holds between two ticks. At 1 kHz on both sides one or two arrive
// per tick; a channel releasing a burst after a stall may deliver more, and the tick only
// wants the newest: when the mailbox is full the newest sample replaces nothing and is
// counted as overflow, which only matters if the tick stopped draining.
constexpr std::size_t kMailbox = 256;

class BusStateLink final : public StateLink {
 public:
  BusStateLink(std::shared_ptr<Bus> bus, const std::string& out_topic, const std::string& in_topic,
               std::uint32_t pair)
      : bus_(std::move(bus)), pair_(pair), mailbox_(kMailbox) {
    const std::string partition = pair_partition(pair);
    writer_ = bus_->state_writer(out_topic, partition);
    reader_ = bus_->pair_state_reader(in_topic, partition, pair,
                                      [this](const WireState& s) { on_sample(s); });
  }
  ~BusStateLink() override {
    reader_.reset();  // no handler call after this
    writer_.reset();
  }

  bool publish(const WireState& s) noexcept override { return writer_->publish(s); }

  bool take_latest(WireState& out) noexcept override {
    bool found = false;
    while (const WireState* s = mailbox_.front()) {
      if (!found || s->seq > out.seq) {
        out = *s;
        found = true;
      }
      mailbox_.pop();
    }
    return found;
  }

  bool take_next(WireState& out) noexcept override { return mailbox_.try_pop(out); }

  bool wait_matched(std::chrono::milliseconds timeout) override {
    // Polling at 10 ms is plenty for a set-up step.
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (writer_->matched() > 0 && reader_->matched() > 0) return true;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }

  std::uint64_t received() const noexcept override {
    return received_.load(std::memory_order_relaxed);
  }
  std::uint64_t other_pair() const noexcept override {
    return other_pair_.load(std::memory_order_relaxed);
  }
  std::uint64_t overflowed() const noexcept override {
    return overflowed_.load(std::memory_order_relaxed);
  }
  std::uint64_t malformed() const noexcept override { return reader_->malformed(); }
  std::uint64_t foreign_keys() const noexcept override { return reader_->foreign_keys(); }
  std::uint64_t over_limits() const noexcept override { return reader_->over_limits(); }

 private:
  // On the transport's receive thread: the only producer of the mailbox.
  void on_sample(const WireState& s) noexcept {
    if (s.pair != pair_) {
      other_pair_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    received_.fetch_add(1, std::memory_order_relaxed);
    if (!mailbox_.try_push(s)) overflowed_.fetch_add(1, std::memory_order_relaxed);
  }

  std::shared_ptr<Bus> bus_;  // declared first: destroyed after the reader and writer
  std::uint32_t pair_;
  util::SpscRing<WireState> mailbox_;
  std::atomic<std::uint64_t> received_{0}, other_pair_{0}, overflowed_{0};
  std::unique_ptr<StateWriter> writer_;
  std::unique_ptr<Subscription> reader_;
};

}  // namespace

std::unique_ptr<StateLink> make_state_link(std::shared_ptr<Bus> bus, const std::string& out_topic,
                                           const std::string& in_topic, std::uint32_t pair) {
  return std::make_unique<BusStateLink>(std::move(bus), out_topic, in_topic, pair);
}

}  // namespace teleop::transport
