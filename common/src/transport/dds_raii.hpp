#pragma once

// Minimal RAII over the Cyclone DDS C API (private to teleop_transport). There is no
// Cyclone C++ binding in Debian 12, and the C handles leak unless deleted exactly once;
// these wrappers make ownership explicit and exception-safe during set-up.

#include <dds/dds.h>

#include <memory>
#include <string>
#include <utility>

#include "teleop/transport/dds_state_link.hpp"

namespace teleop::transport::detail {

/// Throws DdsError naming what failed when rc is a (negative) DDS return code.
inline dds_entity_t check_entity(dds_entity_t rc, const char* what) {
  if (rc < 0) {
    throw DdsError(std::string("DDS: cannot create ") + what + ": " + dds_strretcode(rc));
  }
  return rc;
}

/// Owns one DDS entity (participant, topic, reader, writer, ...): dds_delete() in the
/// destructor. Deleting an entity also deletes its children, so owners should declare
/// the parent first (destroyed last); deleting a child its parent already took is a
/// harmless DDS_RETCODE_BAD_PARAMETER that we ignore.
class Entity {
 public:
  Entity() noexcept = default;
  explicit Entity(dds_entity_t h) noexcept : h_(h) {}
  ~Entity() { reset(); }
  Entity(Entity&& o) noexcept : h_(std::exchange(o.h_, 0)) {}
  Entity& operator=(Entity&& o) noexcept {
    if (this != &o) {
      reset();
      h_ = std::exchange(o.h_, 0);
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  dds_entity_t get() const noexcept { return h_; }
  explicit operator bool() const noexcept { return h_ > 0; }
  void reset() noexcept {
    if (h_ > 0) (void)dds_delete(h_);
    h_ = 0;
  }

 private:
  dds_entity_t h_ = 0;  // 0 = none; valid handles are > 0
};

struct QosDeleter {
  void operator()(dds_qos_t* q) const noexcept { dds_delete_qos(q); }
};
/// Owns a QoS object; DDS copies QoS at entity creation, so it may die right after.
using Qos = std::unique_ptr<dds_qos_t, QosDeleter>;

inline Qos make_qos() {
  Qos q(dds_create_qos());
  if (!q) throw DdsError("DDS: cannot allocate a QoS object");
  return q;
}

}  // namespace teleop::transport::detail
