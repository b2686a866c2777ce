#pragma once

// An in-memory bus for the endpoint's tests: a zero-delay channel. A state written on
// teleop/<role>/state is delivered at once, on the writer's thread, to the readers of
// teleop/<role>/state/delayed; status and stats writers accept everything and go nowhere.
// After set-up (readers and writers made) it allocates nothing, so the allocation tests
// count only the endpoint's own allocations. One pair only: partitions and keys are ignored.
// Its DeviceBus (device()) carries the device boundary's topics (docs/devices.md) the same
// way: a sample written on a topic is delivered at once, on the writer's thread, to that
// topic's readers, with the writer's identity, its joint names (or frame_id) and whether its
// joint names were the reader's.

#include <atomic>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "teleop/runtime/program.hpp"
#include "teleop/transport/dds_error.hpp"
#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::testing {

struct MemoryTopic {
  std::mutex mu;                                // set-up only: registration, never taken by publish
  std::list<transport::StateHandler> handlers;  // stable addresses
  std::atomic<int> readers{0}, writers{0};
};

// One boundary topic: readers of one sample type (the others' lists stay empty).
struct MemoryDeviceTopic {
  struct JointsReader {
    std::vector<std::string> names;
    transport::JointsHandler handler;
  };
  std::mutex mu;  // set-up only
  std::list<JointsReader> joints;
  std::list<transport::WrenchHandler> wrenches;
  std::list<transport::OperatingStateHandler> states;
  std::atomic<int> readers{0}, writers{0};
};

// The boundary's topics in memory: delivered at once to the readers registered so far.
class MemoryDeviceBus final : public transport::DeviceBus {
 public:
  class Writer {
   public:
    Writer(MemoryDeviceTopic& t, std::uint64_t id) : t_(t), id_(id) { ++t_.writers; }
    ~Writer() { --t_.writers; }
    int readers() const { return t_.readers.load(); }

   protected:
    // Calls f(reader) for each of the readers registered before this publish.
    template <class List, class F>
    void each(List& list, F&& f) {
      const int n = t_.readers.load();
      int i = 0;
      for (auto it = list.begin(); i < n && it != list.end(); ++it, ++i) f(*it);
    }
    MemoryDeviceTopic& t_;
    std::uint64_t id_;
  };
  class JointsWriter final : public transport::JointsWriter, Writer {
   public:
    JointsWriter(MemoryDeviceTopic& t, std::uint64_t id, std::vector<std::string> names)
        : Writer(t, id), names_(std::move(names)) {
      if (!transport::set_joint_names(
              wire_, names_.size(), [this](std::size_t i) { return std::string_view(names_[i]); }))
        throw transport::DdsError("memory bus: more than kMaxJoints joint names");
    }
    bool publish(const transport::DeviceJoints& s) noexcept override {
      transport::DeviceJoints rx = s;
      rx.n_name = wire_.n_name;  // the names on the wire: the writer's
      rx.name = wire_.name;
      rx.frame_id = transport::DeviceName{};  // the boundary's JointState frame_id is empty
      rx.t_receive_ns = runtime::realtime_ns();
      rx.writer = id_;
      each(t_.joints, [&](MemoryDeviceTopic::JointsReader& r) {
        rx.names_match = names_.empty() || r.names.empty() || names_ == r.names;
        r.handler(rx);
      });
      return true;
    }
    int matched() const override { return readers(); }

   private:
    std::vector<std::string> names_;
    transport::DeviceJoints wire_;  // n_name and name as sent
  };
  class WrenchWriter final : public transport::WrenchWriter, Writer {
   public:
    WrenchWriter(MemoryDeviceTopic& t, std::uint64_t id, const std::string& frame_id)
        : Writer(t, id) {
      (void)transport::set_device_name(frame_id_, frame_id);  // checked by wrench_writer()
    }
    bool publish(const transport::DeviceWrench& s) noexcept override {
      transport::DeviceWrench rx = s;
      rx.frame_id = frame_id_;
      rx.t_receive_ns = runtime::realtime_ns();
      rx.writer = id_;
      each(t_.wrenches, [&](const transport::WrenchHandler& h) { h(rx); });
      return true;
    }
    int matched() const override { return readers(); }

   private:
    transport::DeviceName frame_id_{};
  };
  class StateWriter final : public transport::OperatingStateWriter, Writer {
   public:
    using Writer::Writer;
    bool publish(const transport::DeviceOperatingState& s) noexcept override {
      each(t_.states, [&](const transport::OperatingStateHandler& h) { h(s); });
      return true;
    }
  };
  class Reader final : public transport::Subscription {
   public:
    explicit Reader(MemoryDeviceTopic& t) : t_(t) {}
    int matched() const override { return t_.writers.load(); }

   private:
    MemoryDeviceTopic& t_;
  };

  std::unique_ptr<transport::JointsWriter> joints_writer(const std::string& topic,
                                                         const std::vector<std::string>& names,
                                                         transport::DeviceQos) override {
    if (topic == refused_writer_topic)  // as a middleware whose permissions lack the topic
      throw transport::DdsError("cannot create a writer on " + topic + ": not permitted");
    transport::check_device_names(names, topic);
    return std::make_unique<JointsWriter>(get(topic), ++writer_ids_, names);
  }
  std::unique_ptr<transport::Subscription> joints_reader(const std::string& topic,
                                                         const std::vector<std::string>& names,
                                                         transport::DeviceQos,
                                                         transport::JointsHandler h) override {
    transport::check_device_names(names, topic);
    return add(topic, [&](MemoryDeviceTopic& t) { t.joints.push_back({names, std::move(h)}); });
  }
  std::unique_ptr<transport::WrenchWriter> wrench_writer(const std::string& topic,
                                                         const std::string& frame_id) override {
    transport::check_device_name(frame_id, topic, true);
    return std::make_unique<WrenchWriter>(get(topic), ++writer_ids_, frame_id);
  }
  std::unique_ptr<transport::Subscription> wrench_reader(const std::string& topic,
                                                         transport::WrenchHandler h) override {
    return add(topic, [&](MemoryDeviceTopic& t) { t.wrenches.push_back(std::move(h)); });
  }
  std::string refused_writer_topic;  // joints_writer() on this topic throws DdsError

  std::unique_ptr<transport::OperatingStateWriter> operating_state_writer(
      const std::string& topic) override {
    return std::make_unique<StateWriter>(get(topic), ++writer_ids_);
  }
  std::unique_ptr<transport::Subscription> operating_state_reader(
      const std::string& topic, transport::OperatingStateHandler h) override {
    return add(topic, [&](MemoryDeviceTopic& t) { t.states.push_back(std::move(h)); });
  }

 private:
  MemoryDeviceTopic& get(const std::string& name) {
    std::lock_guard<std::mutex> lock(mu_);
    return topics_[name];
  }
  template <class F>
  std::unique_ptr<transport::Subscription> add(const std::string& topic, F&& register_handler) {
    MemoryDeviceTopic& t = get(topic);
    {
      std::lock_guard<std::mutex> lock(t.mu);
      register_handler(t);
    }
    ++t.readers;
    return std::make_unique<Reader>(t);
  }
  std::mutex mu_;
  std::map<std::string, MemoryDeviceTopic> topics_;
  std::uint64_t writer_ids_ = 0;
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
  /// The boundary's topics, or none (null) once without_device() was called.
  MemoryDeviceBus& memory_device() noexcept { return device_; }
  transport::DeviceBus* device() noexcept override { return has_device_ ? &device_ : nullptr; }
  void without_device() noexcept { has_device_ = false; }
  std::string refused_topic;  // writers created on this topic refuse every sample

 private:
  MemoryTopic& get(const std::string& name) {
    std::lock_guard<std::mutex> lock(mu_);
    return topics_[name];
  }
  std::mutex mu_;
  std::map<std::string, MemoryTopic> topics_;
  MemoryDeviceBus device_;
  bool has_device_ = true;
};

}  // namespace teleop::testing
