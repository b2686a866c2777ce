#pragma once

// An in-memory bus for the endpoint's tests: a zero-delay channel. A state written on
// teleop/<role>/state is delivered at once, on the writer's thread, to the readers of
// teleop/<role>/state/delayed; status and stats writers accept everything and go nowhere.
// After set-up (readers and writers made) it allocates nothing, so the allocation tests
// count only the endpoint's own allocations. One pair only: partitions and keys are ignored.

#include <atomic>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "teleop/runtime/program.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::testing {

struct MemoryTopic {
  std::mutex mu;                                // set-up only: registration, never taken by publish
  std::list<transport::StateHandler> handlers;  // stable addresses
  std::atomic<int> readers{0}, writers{0};
};

class MemoryBus final : public transport::Bus {
 public:
  class Writer final : public transport::StateWriter {
   public:
    Writer(MemoryTopic& own, MemoryTopic& target, bool refuse)
        : own_(own), target_(target), refuse_(refuse) {
      ++own_.writers;
    }
    bool publish(const transport::WireState& s) noexcept override {
      if (refuse_) return false;  // as a middleware that refuses the sample
      transport::WireState rx = s;
      rx.t_receive_ns = runtime::realtime_ns();
      const int n = target_.readers.load();
      int i = 0;
      for (auto it = target_.handlers.begin(); i < n; ++it, ++i) (*it)(rx);
      return true;
    }
    int matched() const override { return target_.readers.load(); }

   private:
    MemoryTopic& own_;
    MemoryTopic& target_;
    bool refuse_;
  };
  class Reader final : public transport::Subscription {
   public:
    explicit Reader(MemoryTopic& source) : source_(source) {}
    int matched() const override { return source_.writers.load(); }

   private:
    MemoryTopic& source_;
  };
  struct NullStatus final : transport::StatusWriter {
    bool publish(const transport::StatusReport&) noexcept override { return true; }
  };
  struct NullStats final : transport::StatsWriter {
    bool publish(const transport::ChannelStatsReport&) noexcept override { return true; }
  };

  // One pair only here: the partition is ignored.
  std::unique_ptr<transport::StateWriter> state_writer(const std::string& topic,
                                                       const std::string&) override {
    return std::make_unique<Writer>(get(topic), get(topic + "/delayed"), topic == refused_topic);
  }
  std::unique_ptr<transport::Subscription> state_reader(const std::string& topic,
                                                        const std::string&,
                                                        transport::StateHandler h) override {
    MemoryTopic& t = get(topic);
    {
      std::lock_guard<std::mutex> lock(t.mu);
      t.handlers.push_back(std::move(h));
    }
    ++t.readers;
    const std::string source = topic.substr(0, topic.size() - std::string("/delayed").size());
    return std::make_unique<Reader>(get(source));
  }
  std::unique_ptr<transport::StatusWriter> status_writer() override {
    return std::make_unique<NullStatus>();
  }
  std::unique_ptr<transport::Subscription> status_reader(transport::StatusHandler) override {
    return nullptr;
  }
  std::unique_ptr<transport::StatsWriter> stats_writer() override {
    return std::make_unique<NullStats>();
  }
  std::unique_ptr<transport::Subscription> stats_reader(transport::StatsHandler) override {
    return nullptr;
  }
  std::string refused_topic;  // writers created on this topic refuse every sample

 private:
  MemoryTopic& get(const std::string& name) {
    std::lock_guard<std::mutex> lock(mu_);
    return topics_[name];
  }
  std::mutex mu_;
  std::map<std::string, MemoryTopic> topics_;
};

}  // namespace teleop::testing
