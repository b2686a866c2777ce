#pragma once

// What the Fast DDS readers of fastdds_bus.cpp and fastdds_device_bus.cpp share (private to
// teleop_transport): the receive time stamp, the listener-driven reader and the writer.

#include <time.h>

#include <atomic>
#include <cstdint>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>

#include "teleop/transport/dds_error.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::transport::fastdds_detail {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

inline std::int64_t realtime_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// A reader that hands every valid sample to a handler on Fast DDS's receive thread (a
// data-available listener), taking into one preallocated sample: deserializing into vectors
// with enough capacity allocates nothing. Fast DDS calls the listener of one reader from one
// thread at a time. Derived::next(reader, info) takes one sample into its member,
// Derived::deliver(info) hands it on.
template <class Derived>
class FastReader : public Subscription, public dds::DataReaderListener {
 public:
  ~FastReader() override { delete_reader(); }
  int matched() const override {
    dds::SubscriptionMatchedStatus st;
    if (reader_->get_subscription_matched_status(st) != ReturnCode_t::RETCODE_OK) return 0;
    return st.current_count;
  }
  std::uint64_t malformed() const noexcept override {
    return malformed_.load(std::memory_order_relaxed);
  }
  std::uint64_t over_limits() const noexcept override {
    dds::SampleRejectedStatus st;
    if (reader_->get_sample_rejected_status(st) != ReturnCode_t::RETCODE_OK) return 0;
    return static_cast<std::uint64_t>(st.total_count);
  }
  void on_data_available(dds::DataReader* r) override {
    dds::SampleInfo info;
    while (static_cast<Derived*>(this)->next(r, info) == ReturnCode_t::RETCODE_OK) {
      // Invalid samples carry only a dispose/unregister notification (and those Fast DDS 2.9
      // gets from Cyclone land on a wrong instance): ignored, as by the Cyclone reader.
      if (!info.valid_data) continue;
      static_cast<Derived*>(this)->deliver(info);
    }
  }

 protected:
  void create(dds::Subscriber* sub, dds::TopicDescription* topic, const dds::DataReaderQos& qos,
              const std::string& name) {
    sub_ = sub;
    reader_ = sub->create_datareader(topic, qos, this, dds::StatusMask::data_available());
    if (reader_ == nullptr) throw DdsError("Fast DDS: cannot create the reader on " + name);
  }
  // Every derived class calls this first in its destructor, while the members the listener
  // uses still exist (as ListenerReader in dds_state_link.cpp).
  void delete_reader() noexcept {
    if (reader_ == nullptr) return;
    reader_->set_listener(nullptr);
    sub_->delete_datareader(reader_);
    reader_ = nullptr;
  }
  std::atomic<std::uint64_t> malformed_{0};

 private:
  dds::Subscriber* sub_ = nullptr;
  dds::DataReader* reader_ = nullptr;
};

// The writer QoS with no writer-side content filtering (docs/transport.md, "The pitfalls and how
// the project handles them", Teardown): Fast DDS 2.9 adds and removes a matched remote reader's
// filter (our pair readers' key filter, a ROS 2 node's DDSSQL one) on its discovery thread without
// the lock under which write() walks and evaluates the filters, so a reader that came or went
// during a write crashed the writer (teleop-channel's SIGSEGV at the end of a run). The readers
// apply their filters on arrival.
inline dds::DataWriterQos without_writer_side_filters(dds::DataWriterQos q) {
  q.writer_resource_limits().reader_filters_allocation =
      eprosima::fastrtps::ResourceLimitedContainerConfig::fixed_size_configuration(0);
  return q;
}

// A writer of one type; Msg is the generated type, kept as a member so that a publish
// allocates nothing. Each writer is published from one thread at a time (the tick, the
// channel's release thread, a status thread), as the callers do.
template <class Msg, class Report, void (*kFill)(const Report&, Msg&)>
class FastWriter {
 public:
  FastWriter(dds::Publisher* pub, dds::Topic* topic, const dds::DataWriterQos& qos,
             const std::string& name)
      : pub_(pub), writer_(pub->create_datawriter(topic, without_writer_side_filters(qos))) {
    if (writer_ == nullptr) throw DdsError("Fast DDS: cannot create the writer on " + name);
  }
  ~FastWriter() { pub_->delete_datawriter(writer_); }
  bool write(const Report& r) noexcept {
    try {
      kFill(r, msg_);
      return writer_->write(&msg_);
    } catch (...) {
      // Only the report writers' role string can throw (an allocation); count it as refused.
      return false;
    }
  }
  int matched() const {
    dds::PublicationMatchedStatus st;
    if (writer_->get_publication_matched_status(st) != ReturnCode_t::RETCODE_OK) return 0;
    return st.current_count;
  }
  Msg& msg() { return msg_; }

 private:
  dds::Publisher* pub_;
  dds::DataWriter* writer_;
  Msg msg_;
};

}  // namespace teleop::transport::fastdds_detail
