#pragma once

// One row of a real-time loop's CSV log, filled at the tick (the endpoint's <role>.csv,
// docs/runtime.md, "Files"; teleop-device's <role>-device.csv, docs/devices.md): taken from
// the writer's queue, filled column by column in the order of the log's columns, committed.
// No allocation, no lock, no throw: a full queue drops the row (the writer counts it).

#include <Eigen/Core>

#include "teleop/runtime/csv_log_writer.hpp"
#include "teleop/sim/endpoint.hpp"

namespace teleop::runtime {

class LogRow {
 public:
  explicit LogRow(CsvLogWriter& log) noexcept : log_(log), row_(log.begin_row()) {}

  /// False when the queue was full: nothing may be put, the row is dropped.
  bool taken() const noexcept { return row_ != nullptr; }
  void put(double v) noexcept { (*row_)[c_++] = v; }
  void put(const Eigen::VectorXd& v) noexcept {
    for (Eigen::Index i = 0; i < v.size(); ++i) (*row_)[c_++] = v[i];
  }
  /// The columns every loop's log starts with: t, then the plant's q and q̇.
  void put_motion(double t, const sim::Endpoint& ep) noexcept {
    put(t);
    put(ep.q());
    put(ep.qd());
  }
  /// The follower's contact force: the environment's true one, the sensor's measured one (N).
  void put_forces(const sim::Endpoint& ep) noexcept {
    put(ep.true_force());
    put(ep.measured_force());
  }
  /// Hands the row to the writer thread.
  void commit() noexcept { log_.commit(); }

 private:
  CsvLogWriter& log_;
  CsvLogWriter::Row* row_;
  int c_ = 0;
};

}  // namespace teleop::runtime
