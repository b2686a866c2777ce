#pragma once

// The Cyclone DDS bus's device boundary (dds_device_bus.cpp; private to teleop_transport).

#include <dds/dds.h>

#include <memory>

#include "teleop/transport/device_link.hpp"

namespace teleop::transport::detail {

/// The boundary's readers and writers on `participant` (not owned: it must outlive them).
std::unique_ptr<DeviceBus> make_dds_device_bus(dds_entity_t participant);

}  // namespace teleop::transport::detail
