#pragma once

// What `teleop run` and `teleop merge` do with the files the three programs leave in the run
// directory (issue 3, item 6): merge DIR/leader.csv and DIR/follower.csv into one CSV with the
// columns of `teleop sim` (sim::Columns), compute the metrics from the merged rows with the
// batch simulator's own sim::MetricsAccumulator, and gather the loop and channel counters
// of DIR/leader.json, DIR/follower.json and DIR/channel.json into the summary's "runtime"
// object. No DDS, no processes: everything here works on files, so it is unit-tested on
// synthetic logs (tests/system/test_run_logs.cpp). It is the io layer's, so `teleop merge`'s code
// and the CSV fuzzer link no DDS library (the ctest io_links_no_dds checks fuzz_csv).
//
// The per-side logs (one row per control tick k = 0..K, t = k·h, joints 1-based):
//   leader.csv:   t, ql_i, dql_i, qf_rx_i, taul_i, xil_i, fe_rx, d_bwd, mode, coupling,
//                 rx_seq, wake_late_us
//   follower.csv: t, qf_i, dqf_i, ql_rx_i, tauf_i, xif_i, fe, fe_meas, d_fwd, e_follower,
//                 e_leader, mode, coupling, rx_seq, wake_late_us
// `mode` is a transport::WireMode (0 starting, 1 engaged, 2 safe-hold, 3 stopped).

#include <array>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/sim/cut_metrics.hpp"
#include "teleop/sim/metrics.hpp"
#include "teleop/sim/trajectory_log.hpp"
#include "teleop/util/error.hpp"

namespace teleop::io {

/// A log file that is missing, unreadable or malformed; what() names the file (and the
/// line or column at fault). A failed run's output (exit 1, util/error.hpp).
class RunLogError : public RunError {
 public:
  using RunError::RunError;
};

/// A numeric CSV file: a header line of column names, then rows of numbers.
struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<double> values;  // row-major, header.size() per row
  /// The last line was incomplete (the writer was stopped mid-line) and was dropped.
  bool dropped_partial_line = false;

  std::size_t columns() const { return header.size(); }
  std::size_t rows() const { return header.empty() ? 0 : values.size() / header.size(); }
  const double* row(std::size_t r) const { return values.data() + r * header.size(); }
  /// Index of the named column, -1 if absent.
  int column(const std::string& name) const;
};

/// Reads a numeric CSV (numbers as written by %.10g, "nan"/"inf" included). A last line
/// with too few fields or a broken number is taken as a write cut short by a stop and
/// dropped (dropped_partial_line); the same anywhere else is an error. Throws RunLogError.
CsvTable read_csv_table(const std::string& path);

/// The merged run: the rows both sides logged, in the `teleop sim` layout.
struct MergedLogs {
  explicit MergedLogs(int dof) : log(dof) {}
  sim::TrajectoryLog log;  // columns sim::Columns(dof): ticks first_tick, ... both logged
  sim::Metrics metrics;    // sim::MetricsAccumulator over those rows (docs/simulation.md §5)
  long first_tick = 0;     // tick of the first merged row (0 unless a side started late)
  long last_tick = 0;      // tick of the last merged row (K unless a side stopped early)
  std::size_t leader_rows = 0, follower_rows = 0;  // rows read from each file
  /// Rows per WireMode 0..3 on each side, over the merged rows (all zero when a file has
  /// no `mode` column).
  std::array<long, 4> leader_modes{}, follower_modes{};
  std::vector<std::string> warnings;  // e.g. one file shorter than the other
  /// The scenario's cutting task (add_cut_metrics): its metrics and the tool path.
  std::optional<sim::CutMetrics> cut;
  sim::CutPath cut_path;
};

/// Merges the two sides' logs row by row (row k of each is tick k; their t must agree to
/// 1e-9 s). If one is shorter (a side was interrupted), the common prefix is used and a
/// warning says so; rows beyond tick K = round(duration / period) are ignored (warning). Metrics as
/// in sim::Simulation: tracking error ‖ql − qf‖ from leader row k and follower row k, delayed
/// tracking error ‖ql_rx − qf‖, energies and the contact force from the follower row; settle tick
/// from `duration` (s) and `period` (s). Throws RunLogError on a missing or malformed file, a
/// header without the needed columns, a joint count other than `dof`, t disagreeing between the
/// files, or no common row.
MergedLogs merge_run_logs(const std::string& leader_csv, const std::string& follower_csv, int dof,
                          double period, double duration);

/// The cutting task's metrics of a merged run, when the scenario has one (`cut`; docs/simulation.md
/// §7): the batch simulator's sim::CutMetricsAccumulator over the merged rows, with the tool
/// point from the follower's logged joint angles and velocities (the scenario's follower
/// model, updated as sim::Simulation::run has it at the tick state) and the logged true contact
/// force `fe`. Fills m.cut and m.cut_path; nothing without a cutting task.
void add_cut_metrics(const config::Scenario& s, MergedLogs& m);

/// The "runtime" object of summary.json from the programs' JSON summaries:
/// {"leader"|"follower": {"period_jitter_us": {"p50","p99","p999","max"}, "overruns",
///  "rejected", "safe_hold_entries", "samples_received"},
///  "channel": {"forward"|"backward": {"received","forwarded","dropped","duplicated",
///              "release_error_us": {"p50","p99","max"}}}}
/// The channel's counters are its totals ("forward", "backward" of channel.json) or, with
/// channel_pair >= 0 (several pairs through one channel), those of "per_pair": {"P": ...}.
/// Tolerant: a missing or unreadable file, or a missing key, is left out and reported in
/// `warnings` ("<file>: no key ..."); nothing here throws for bad content.
nlohmann::json runtime_summary_json(const std::string& leader_json,
                                    const std::string& follower_json,
                                    const std::string& channel_json,
                                    std::vector<std::string>& warnings, long channel_pair = -1);

/// One controller's summary entry of a distributed run: the metrics of `merged`, Theorem 1
/// per channel for the scenario's profiles over its K ticks (as `teleop sim` computes it),
/// wall_time_s as given; interrupted (at the last merged tick) when fewer than the K + 1
/// rows of the scenario were merged.
ControllerSummary run_controller_summary(const config::Scenario& s, const std::string& type,
                                         const MergedLogs& merged, double wall_time_s);

/// summary.json of `teleop run`: summary_json's document (the `teleop sim` schema) for
/// the one controller, plus "runtime" (runtime_summary_json).
nlohmann::json run_summary_json(const config::Scenario& s, const ControllerSummary& c,
                                const nlohmann::json& runtime);

/// One pair's results of a distributed run, as written by write_run_results.
struct RunResults {
  explicit RunResults(int dof) : merged(dof) {}
  MergedLogs merged;
  ControllerSummary summary;
  nlohmann::json runtime;       // the "runtime" object
  nlohmann::json summary_json;  // what DIR/summary.json holds
};

/// What `teleop run` (after the programs end) and `teleop merge DIR` write: from
/// DIR/leader.csv, DIR/follower.csv, DIR/leader.json, DIR/follower.json and `channel_json`
/// (channel_pair as in runtime_summary_json), the merged DIR/<controller>.csv (the
/// `teleop sim` columns), DIR/summary.json (the `teleop sim` schema plus "runtime") and, with
/// a cutting task, DIR/cut_<controller>.csv (the tool path, as `teleop sim` writes it), for
/// the scenario `s` as the programs ran it. Warnings are appended to `warnings`. Throws
/// RunLogError (logs) or std::runtime_error (writing).
RunResults write_run_results(const config::Scenario& s, const std::string& dir,
                             const std::string& channel_json, long channel_pair, double wall_time_s,
                             std::vector<std::string>& warnings);

}  // namespace teleop::io
