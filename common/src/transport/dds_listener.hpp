#pragma once

// What the Cyclone DDS readers of dds_state_link.cpp and dds_device_bus.cpp share (private to
// teleop_transport): the receive time stamp and the listener-driven reader.

#include <time.h>

#include <cstdint>
#include <memory>
#include <string>

#include "dds_raii.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::transport::detail {

inline std::int64_t realtime_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// A reader that hands every valid sample to a handler on Cyclone's delivery thread (a
// data-available listener). Taking the samples as they arrive is what lets the receiver
// know the arrival time of each one (Cyclone 0.10 has no reception timestamp in
// dds_sample_info_t), and what lets the endpoint's tick take the newest sample from a
// lock-free mailbox instead of calling into DDS.
template <class Derived>
class ListenerReader : public Subscription {
 public:
  int matched() const override {
    dds_subscription_matched_status_t st{};
    if (dds_get_subscription_matched_status(reader_.get(), &st) != DDS_RETCODE_OK) return 0;
    return static_cast<int>(st.current_count);
  }
  std::uint64_t over_limits() const noexcept override {
    dds_sample_rejected_status_t st{};
    if (dds_get_sample_rejected_status(reader_.get(), &st) != DDS_RETCODE_OK) return 0;
    return st.total_count;
  }
  ~ListenerReader() override { reader_.reset(); }

 protected:
  // Every derived class calls this first in its own destructor: deleting the reader makes
  // Cyclone wait for a listener call in progress and stop calling, and that must happen
  // while the derived object's members (the handler, the receive slots) are still alive.
  // In the base destructor it would be too late: they are destroyed before it runs.
  void delete_reader() noexcept { reader_.reset(); }
  void create(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
              const std::string& name) {
    std::unique_ptr<dds_listener_t, void (*)(dds_listener_t*)> l(dds_create_listener(this),
                                                                 dds_delete_listener);
    if (!l) throw DdsError("DDS: cannot allocate a listener");
    dds_lset_data_available(l.get(), &ListenerReader::on_data);
    reader_ = Entity(check_entity(dds_create_reader(participant, topic, qos, l.get()),
                                  ("reader on " + name).c_str()));
  }
  dds_entity_t reader() const noexcept { return reader_.get(); }

 private:
  static void on_data(dds_entity_t rd, void* arg) { static_cast<Derived*>(arg)->drain(rd); }
  Entity reader_;
};

}  // namespace teleop::transport::detail
