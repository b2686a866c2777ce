#pragma once

// The Fast DDS bus's device boundary (fastdds_device_bus.cpp; private to teleop_transport).

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <memory>

#include "teleop/transport/device_link.hpp"

namespace teleop::transport::fastdds_detail {

/// The boundary's readers and writers on `participant` (not owned: it must outlive them,
/// and the DeviceBus must be destroyed before the participant's entities are deleted).
/// Registers the boundary's types on it.
std::unique_ptr<DeviceBus> make_fastdds_device_bus(eprosima::fastdds::dds::DomainParticipant* p);

}  // namespace teleop::transport::fastdds_detail
