#pragma once

// A recording (`teleop record`, docs/recording.md) as the run logs `teleop merge` and `teleop
// report` work on (docs/recording.md, "Recordings as input"): the state samples of one pair,
// decoded with the project's MCAP reader and CdrReader, turned into the rows the merge of
// leader.csv and follower.csv gives (io::MergedLogs), with the same metrics code. No DDS:
// everything here works on the file's bytes.
//
// What the wire carries is the tick's state: sample seq k of a side is row k of its CSV (q,
// q̇, τ, and from the follower the measured force); the remote state a side held at tick k
// is the remote sample whose seq its sample k echoes; the measured delay comes from the
// echoed send and hold times. The follower's true contact force and the energies are
// recomputed from the logged joint states with the scenario's models, as the follower
// computed them (sim::EnergyMonitor). The controllers' internal states xil_i, xif_i are not
// on the wire: NaN in the rows.

#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/mcap/mcap_reader.hpp"
#include "teleop/io/run_logs.hpp"

namespace teleop::mcap {

/// The StateSample layout this reader decodes: transport::kWireVersion (the io layer does not
/// see the transport's headers; runtime/ros2_messages.cpp asserts that the two are equal).
inline constexpr std::uint16_t kStateWireVersion = 2;

/// One teleop_msgs/msg/StateSample (msg/teleop_msgs/StateSample.msg).
struct StateMessage {
  static constexpr std::size_t kMaxJoints = 32, kMaxForce = 6;
  std::uint32_t pair = 0;
  std::uint16_t wire_version = 0;
  std::uint8_t role = 0, mode = 0;
  std::uint64_t session = 0;
  std::int64_t seq = 0, t_send_ns = 0, echo_seq = 0, echo_t_send_ns = 0, echo_hold_ns = 0;
  std::size_t joints = 0, forces = 0;
  double q[kMaxJoints] = {}, qd[kMaxJoints] = {}, tau[kMaxJoints] = {}, force[kMaxForce] = {};
  double wave[kMaxJoints] = {};  // one per joint
  double energy = 0.0;
};

/// Decodes one CDR StateSample of this layout (wire_version transport::kWireVersion); false
/// with `error` = "byte N: expected <field>" otherwise (a recording of the layout before,
/// without the number, reads its role byte as the version: "expected StateSample.wire_version
/// 2, found 0").
bool decode_state_message(const std::uint8_t* data, std::size_t size, StateMessage& out,
                          std::string& error);

/// The last teleop/status report of one role and the last teleop/channel/stats report of
/// one direction, as decoded (the fields of msg/teleop_msgs/*.msg the summary uses).
struct StatusMessage {
  std::string role;
  std::uint32_t pair = 0;
  std::uint64_t ticks = 0, overruns = 0, rejected = 0, samples_received = 0, safe_hold_entries = 0,
                lost = 0;
  std::uint8_t fault = 0;
};
struct StatsMessage {
  std::uint32_t pair = 0;
  std::uint8_t direction = 0;
  std::uint64_t received = 0, forwarded = 0, dropped = 0, duplicated = 0, upstream_lost = 0;
  double release_error_p50_us = 0, release_error_p99_us = 0, release_error_max_us = 0;
};

/// One side's sample at one tick, as kept for the merge: q, q̇, τ (joints each), then force.
struct TickSample {
  std::uint8_t mode = 0;
  std::int64_t t_send_ns = 0, echo_seq = 0, echo_t_send_ns = 0, echo_hold_ns = 0;
  std::uint32_t joints = 0;
  std::vector<double> values;  // q_1..n, qd_1..n, tau_1..n, force...
  const double* q() const { return values.data(); }
  const double* qd() const { return values.data() + joints; }
  const double* tau() const { return values.data() + 2 * joints; }
  double force() const { return values.size() > 3 * joints ? values[3 * joints] : 0.0; }
};

/// What a recording holds of one pair.
struct RecordedPair {
  std::uint32_t pair = 0;
  /// Each side's samples by seq (= tick), from its own state topic, gaps filled from the
  /// channel's relayed copy; the final "stopped" sample (sent after the last tick) left out.
  std::map<std::int64_t, TickSample> leader, follower;
  std::map<std::string, StatusMessage> status;  // by role: "leader", "follower", "channel"
  std::map<int, StatsMessage> stats;            // by direction: 0 forward, 1 backward
};

struct Recording {
  std::string path;
  ReadResult read;                   // the reader's view: channels, counts, error
  std::vector<std::uint32_t> pairs;  // the pairs with state channels, ascending
  RecordedPair pair;                 // the one asked for
};

/// Reads `path` and decodes pair `pair` (-1: the recording's only pair). Throws
/// McapError "<path>: offset N: expected ..." for a file the reader refuses (truncated,
/// corrupt), "<path>: channel T message S: byte N: expected ..." for a message that is not
/// its schema, and "<path>: ..." for a pair that is not there or no state samples.
Recording read_recording(const std::string& path, long pair);
/// The same on a file image (path names it in the errors).
Recording read_recording(const std::uint8_t* data, std::size_t size, const std::string& path,
                         long pair);

/// The merged rows and metrics of the recorded pair for the scenario the programs ran (as
/// io::merge_run_logs from the CSVs; warnings for ticks the recording lacks). Throws
/// io::RunLogError for samples that do not fit the scenario (joint count) or no tick
/// both sides sent within 0..K.
io::MergedLogs merge_recording(const Recording& r, const config::Scenario& s);

/// The "runtime" object of summary.json from the recording's last status and statistics
/// reports (the keys io::runtime_summary_json has that the reports carry; the loops'
/// jitter is not on the wire: left out, with a warning).
nlohmann::json recording_runtime_json(const Recording& r, std::vector<std::string>& warnings);

}  // namespace teleop::mcap
