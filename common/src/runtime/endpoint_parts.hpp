#pragma once

// What one endpoint (teleop-leader, teleop-follower) is made of (docs/runtime.md, "Code map"):
// the plant with its controller, the receive-side protocol, the remote side as the controller
// sees it, the link to the channel and the logs. All of it is built and sized here, from the
// scenario and the options, before the loop starts (EndpointLoop, endpoint_loop.hpp): after
// construction nothing in these parts allocates in a tick.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/control/controller.hpp"
#include "teleop/delay/delay_profile.hpp"
#include "teleop/runtime/csv_log_writer.hpp"
#include "teleop/runtime/device_check.hpp"
#include "teleop/runtime/endpoint_device.hpp"
#include "teleop/runtime/endpoint_runner.hpp"
#include "teleop/runtime/latency_histogram.hpp"
#include "teleop/runtime/peer_protocol.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/sim/energy_monitor.hpp"
#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport.hpp"

namespace teleop::runtime {

/// The remote side as the controller sees it: the newest accepted sample (zero-order hold)
/// and the delay measured on it (docs/runtime.md, "Delay measurement").
struct RemoteView {
  RemoteView(int n, bool clock_sync, double cutoff_hz);

  /// Takes an accepted sample at the tick of run time t (s): the held state, the echo
  /// fields for the next own sample, the one-way and round-trip delays. No allocation.
  void take(const transport::WireState& s, double t) noexcept;

  std::int64_t real_t0 = 0;     // CLOCK_REALTIME ns of run time 0, set once the origin is fixed
  bool clock_sync;              // the one-way delay is measurable (synchronized clocks)
  sim::StateSample sample;      // the held remote state (until the first: its configured start)
  double measured_delay = 0.0;  // s, the newest measured delay
  control::DelayRateEstimator estimator;
  LatencyHistogram one_way{250'000, 20.0};  // µs, 20 µs bins up to 5 s
  LatencyHistogram rtt_half{250'000, 20.0};
  std::int64_t echo_seq = -1, echo_t_send = 0, echo_t_receive = 0;
};

/// The CSV columns of one side's <role>.csv (the `teleop sim` columns that side knows, then the
/// runtime's own): docs/runtime.md, "Files".
std::vector<std::string> side_columns(control::Role role, int n);

/// The parts of one endpoint, built from the scenario `s` and the options `o` on `bus`.
struct EndpointParts {
  /// Builds every part in this order: the plant (the factories throw for a scenario they
  /// refuse), the link, the status writer, the device link when the scenario's device of
  /// this side is external (s.device.external(role)) and the joint_states writer
  /// (transport::DdsError), the CSV log writer (std::runtime_error if DIR/<role>.csv cannot
  /// be opened).
  EndpointParts(const config::Scenario& s, const EndpointRunOptions& o,
                const std::shared_ptr<transport::Bus>& bus);

  control::Role role;
  const char* role_name;            // "leader", "follower": the file names and the status reports
  std::string program;              // "teleop-leader", "teleop-follower": the messages
  const char* out_topic;            // teleop/<role>/state
  const char* in_topic;             // teleop/<remote role>/state/delayed
  std::string csv_path, json_path;  // DIR/<role>.csv, DIR/<role>.json

  // The plant and its controller: the step code `teleop sim` runs (sim::Endpoint), and for
  // the follower the energy monitor of the pair (passivity, docs/models.md).
  std::unique_ptr<sim::Endpoint> plant;
  std::unique_ptr<sim::EnergyMonitor> energy;  // follower only, else null
  // The remote data's delay profile: its bound sizes the protocol's windows, its rate
  // d'(t) goes to the controller when the channel shares the time origin (--start-at).
  std::unique_ptr<delay::DelayProfile> remote_profile;
  PeerProtocol protocol;
  RemoteView remote;  // starts at the remote side's configured state (system.md)

  // The link to the channel and the status topic.
  std::unique_ptr<transport::StateLink> link;
  std::unique_ptr<transport::StatusWriter> status_out;

  // The device boundary (docs/devices.md): with the device external, the plant is the
  // device's measured state (sim::Endpoint::set_measured) and its torque the command sent.
  bool external;
  transport::DeviceEndpoint boundary;  // the topics' namespace, pair, side, joint names
  std::string state_topic;             // the DDS topic of measured_js, for the messages
  std::unique_ptr<transport::DeviceClientLink> device;  // external only, else null
  DeviceSampleCheck device_check;  // every measured state the tick takes passes it
  DeviceGuard device_guard;        // fresh valid state, or safe-hold as for a lost peer
  model::Vector3 force_direction;  // follower: n̂, the measured wrench's part that is F̂_e
  // <ns>/pair<N>/<side>/joint_states every joint_states_every ticks (0: not published:
  // device.joint_states_rate 0, a bus without the boundary's topics, or a writer the
  // middleware refused, e.g. DDS Security permissions without the topic; joint_states_off).
  std::unique_ptr<transport::JointsWriter> joint_states;
  std::string joint_states_topic;
  long joint_states_every;
  std::string joint_states_off;  // why none ("" when published)

  // The logs: the CSV writer thread and the loop's histograms for <role>.json.
  std::unique_ptr<CsvLogWriter> log;
  LatencyHistogram wake_late{100'000, 1.0};  // µs, 1 µs bins up to 100 ms
  /// µs from the wake-up to the end of the tick's integration: what one tick costs (the
  /// Panda's KDL model beside the 2-link arm, bench/runtime_bench.sh --panda).
  LatencyHistogram tick_work{100'000, 1.0};
};

}  // namespace teleop::runtime
