#include "teleop/runtime/endpoint_parts.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "teleop/transport/dds_error.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {
namespace {

using control::Role;

PeerProtocolConfig protocol_config(const config::Scenario& s, const EndpointRunOptions& o,
                                   double max_delay) {
  const config::RuntimeSpec& rt = s.runtime;
  const Eigen::VectorXd& remote_q0 = o.role == Role::kLeader ? s.follower.q0 : s.leader.q0;
  PeerProtocolConfig c;
  c.pair = o.pair;
  c.remote_role = o.role == Role::kLeader ? transport::kWireFollower : transport::kWireLeader;
  c.dof = s.dof();
  c.period = s.control_period;
  c.joint_limit = rt.joint_limit;
  c.velocity_limit = rt.velocity_limit;
  c.position_step_limit = rt.position_step_limit;
  c.force_limit = rt.force_limit;
  c.max_delay = max_delay;
  c.max_clock_offset = rt.max_clock_offset;
  c.clock_sync = rt.clock_sync;
  c.watchdog_timeout = rt.watchdog_timeout;
  c.rearm_time = rt.rearm_time;
  c.rearm_ramp = rt.rearm_ramp;
  c.t0_realtime_ns = o.start_at_ns;
  for (int i = 0; i < c.dof; ++i) c.initial_q[static_cast<std::size_t>(i)] = remote_q0[i];
  return c;
}

// The remote side's configured initial state, as the batch simulator's sample 0: q0 at rest
// and, from the follower, the force its sensor reads there (system.md): the remote endpoint
// built once and measured at t = 0.
RemoteView initial_remote_view(const config::Scenario& s, Role role) {
  RemoteView remote(s.dof(), s.runtime.clock_sync, s.controller.eta_cutoff_hz);
  const Role remote_role = role == Role::kLeader ? Role::kFollower : Role::kLeader;
  config::make_endpoint(s, remote_role, s.controller_type)->measure(0, 0.0, remote.sample);
  return remote;
}

std::unique_ptr<sim::EnergyMonitor> energy_monitor(const config::Scenario& s,
                                                   const sim::Endpoint& follower) {
  if (follower.role() != Role::kFollower) return nullptr;
  return std::make_unique<sim::EnergyMonitor>(config::make_robot(s.leader.robot),
                                              *follower.environment());
}

std::unique_ptr<transport::DeviceClientLink> device_link(const config::Scenario& s, Role role,
                                                         const std::shared_ptr<transport::Bus>& bus,
                                                         const transport::DeviceEndpoint& where) {
  if (!s.device.external(role)) return nullptr;
  return transport::make_device_client_link(bus, where);
}

// The line of action the follower's sensor measures along; the leader's is unused.
model::Vector3 measured_direction(const sim::Endpoint& plant) {
  const env::Environment* e = plant.environment();
  return e != nullptr ? e->direction() : model::Vector3::UnitX();
}

// Ticks between two joint_states samples at `rate` Hz (0: off).
long ticks_between(double rate, double h) {
  return rate > 0.0 ? std::max(1L, std::lround(1.0 / (rate * h))) : 0;
}

}  // namespace

RemoteView::RemoteView(int n, bool clock_sync, double cutoff_hz)
    : clock_sync(clock_sync), estimator(cutoff_hz) {
  sample.resize(n);
}

void RemoteView::take(const transport::WireState& s, double t) noexcept {
  const int n = static_cast<int>(sample.q.size());
  sample.seq = static_cast<long>(s.seq);
  sample.t = static_cast<double>(s.t_send_ns - real_t0) * 1e-9;
  sample.q = Eigen::Map<const Eigen::VectorXd>(s.q.data(), n);
  sample.qd = Eigen::Map<const Eigen::VectorXd>(s.qd.data(), n);
  sample.wave = Eigen::Map<const Eigen::VectorXd>(s.wave.data(), n);
  sample.energy = s.energy;
  sample.force = s.n_force > 0 ? s.force[0] : 0.0;
  echo_seq = s.seq;
  echo_t_send = s.t_send_ns;
  echo_t_receive = s.t_receive_ns;
  const double d_one_way = static_cast<double>(s.t_receive_ns - s.t_send_ns) * 1e-9;
  one_way.add(d_one_way * 1e6);
  double d_rtt = std::numeric_limits<double>::quiet_NaN();
  if (s.echo_seq >= 0 && s.echo_t_send_ns > 0) {
    d_rtt = 0.5 * static_cast<double>(s.t_receive_ns - s.echo_t_send_ns - s.echo_hold_ns) * 1e-9;
    rtt_half.add(d_rtt * 1e6);
  }
  const double d = clock_sync ? d_one_way : d_rtt;
  if (std::isfinite(d)) {
    measured_delay = d;
    estimator.update(t, d);
  }
}

std::vector<std::string> side_columns(Role role, int n) {
  std::vector<std::string> c{"t"};
  auto group = [&](const char* name) {
    for (int i = 1; i <= n; ++i) c.push_back(std::string(name) + "_" + std::to_string(i));
  };
  if (role == Role::kLeader) {
    for (const char* g : {"ql", "dql", "qf_rx", "taul", "xil"}) group(g);
    for (const char* x : {"fe_rx", "d_bwd"}) c.emplace_back(x);
  } else {
    for (const char* g : {"qf", "dqf", "ql_rx", "tauf", "xif"}) group(g);
    for (const char* x : {"fe", "fe_meas", "d_fwd", "e_follower", "e_leader"}) c.emplace_back(x);
  }
  for (const char* x : {"mode", "coupling", "rx_seq", "wake_late_us"}) c.emplace_back(x);
  return c;
}

EndpointParts::EndpointParts(const config::Scenario& s, const EndpointRunOptions& o,
                             const std::shared_ptr<transport::Bus>& bus)
    : role(o.role),
      role_name(o.role == Role::kLeader ? "leader" : "follower"),
      program(std::string("teleop-") + role_name),
      out_topic(o.role == Role::kLeader ? transport::kLeaderStateTopic
                                        : transport::kFollowerStateTopic),
      in_topic(o.role == Role::kLeader ? transport::kFollowerDelayedTopic
                                       : transport::kLeaderDelayedTopic),
      csv_path(o.out_dir + "/" + role_name + ".csv"),
      json_path(o.out_dir + "/" + role_name + ".json"),
      plant(config::make_endpoint(s, o.role, s.controller_type)),
      energy(energy_monitor(s, *plant)),
      remote_profile(config::make_delay(o.role == Role::kLeader ? s.backward : s.forward)),
      protocol(protocol_config(s, o, remote_profile->upper_bound())),
      remote(initial_remote_view(s, o.role)),
      link(transport::make_state_link(bus, out_topic, in_topic, o.pair)),
      status_out(bus->status_writer()),
      external(s.device.external(o.role)),
      boundary(device_boundary(s, o.role, o.pair)),
      state_topic(transport::ros_to_dds_topic(transport::device_topic(
          boundary.ros_namespace, o.pair, boundary.side, transport::kMeasuredJs))),
      device(device_link(s, o.role, bus, boundary)),
      device_check(device_state_limits(s)),
      device_guard(s.device.state_timeout, s.runtime.rearm_time, s.runtime.rearm_ramp),
      force_direction(measured_direction(*plant)),
      joint_states_topic(transport::ros_to_dds_topic(transport::device_topic(
          boundary.ros_namespace, o.pair, boundary.side, transport::kJointStates))),
      joint_states_every(ticks_between(s.device.joint_states_rate, s.control_period)),
      log(std::make_unique<CsvLogWriter>(csv_path, side_columns(o.role, s.dof()))) {
  if (joint_states_every == 0) {
    joint_states_off = "device.joint_states_rate is 0";
  } else if (transport::DeviceBus* d = bus->device(); d == nullptr) {
    joint_states_every = 0;
    joint_states_off = "the transport has no device boundary topics";
  } else {
    // For ROS 2 tools only: a refused writer (say, permissions of an older PKI) is no reason
    // not to run; the summary says why there is none.
    try {
      joint_states = d->joints_writer(joint_states_topic, boundary.joint_names,
                                      transport::DeviceQos::kDefault);
    } catch (const transport::DdsError& e) {
      joint_states_every = 0;
      joint_states_off = std::string("the middleware refused the writer: ") + e.what();
    }
  }
}

}  // namespace teleop::runtime
