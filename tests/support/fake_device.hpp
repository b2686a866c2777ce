#pragma once

// A device outside the endpoint for the endpoint's tests (docs/devices.md): what
// teleop-device or a driver would be, over a bus with a DeviceBus (the in-memory one,
// memory_bus.hpp). It publishes measured states on <side>/measured_js (and, at the
// follower, a wrench on measured_cf) when the test says so, and keeps every command the
// endpoint sends on servo_jf. Its states follow a scripted motion around q0, stamped at the
// device's tick times t_k = k·h of the run's origin. After construction nothing allocates
// (the command list is reserved), so the allocation tests may run it.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::testing {

class FakeDevice {
 public:
  /// where: the endpoint's boundary (runtime::device_boundary); real_t0: CLOCK_REALTIME ns of
  /// run time 0; names: the joint names its states carry (default: the model's).
  FakeDevice(transport::Bus& bus, const transport::DeviceEndpoint& where, const Eigen::VectorXd& q0,
             double h, std::int64_t real_t0, const std::vector<std::string>* names = nullptr)
      : q0_(q0), h_(h), real_t0_(real_t0) {
    transport::DeviceBus& d = *bus.device();
    auto topic = [&](const char* leaf) {
      return transport::ros_to_dds_topic(
          transport::device_topic(where.ros_namespace, where.pair, where.side, leaf));
    };
    states_ = d.joints_writer(topic(transport::kMeasuredJs),
                              names != nullptr ? *names : where.joint_names,
                              transport::DeviceQos::kSensorData);
    wrench_ = d.wrench_writer(topic(transport::kMeasuredCf), where.base_frame);
    commands.reserve(100'000);
    commands_in_ = d.joints_reader(topic(transport::kServoJf), where.joint_names,
                                   transport::DeviceQos::kSensorData,
                                   [this](const transport::DeviceJoints& c) {
                                     if (commands.size() < commands.capacity())
                                       commands.push_back(c);
                                   });
  }

  /// The state of device tick k: q0 + a slow sine per joint, its velocity, some effort.
  transport::DeviceJoints state(long k) const {
    transport::DeviceJoints s;
    const int n = static_cast<int>(q0_.size());
    s.n_position = s.n_velocity = s.n_effort = n;
    s.stamp_ns = stamp(k);
    const double t = static_cast<double>(k) * h_;
    for (int i = 0; i < n; ++i) {
      const auto j = static_cast<std::size_t>(i);
      const double w = 2.0 + i;  // rad/s
      s.position[j] = q0_[i] + 0.05 * std::sin(w * t);
      s.velocity[j] = 0.05 * w * std::cos(w * t);
      s.effort[j] = 0.1 * (i + 1);
    }
    return s;
  }
  std::int64_t stamp(long k) const {
    return real_t0_ + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * h_ * 1e9));
  }
  /// Publishes state(k), or s as given.
  void publish(long k) { states_->publish(state(k)); }
  void publish(const transport::DeviceJoints& s) { states_->publish(s); }
  /// The contact wrench at its tick (N, base frame).
  void publish_wrench(long k, const Eigen::Vector3d& f) {
    transport::DeviceWrench w;
    w.stamp_ns = stamp(k);
    for (int i = 0; i < 3; ++i) w.force[static_cast<std::size_t>(i)] = f[i];
    wrench_->publish(w);
  }

  std::vector<transport::DeviceJoints> commands;  // every command received, in order

 private:
  Eigen::VectorXd q0_;
  double h_;
  std::int64_t real_t0_;
  std::unique_ptr<transport::JointsWriter> states_;
  std::unique_ptr<transport::WrenchWriter> wrench_;
  std::unique_ptr<transport::Subscription> commands_in_;
};

}  // namespace teleop::testing
