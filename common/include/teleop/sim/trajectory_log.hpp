#pragma once

#include <string>
#include <vector>

namespace teleop::sim {

/// The per-tick columns of `teleop sim` (and of the distributed logs), joints from 1:
/// t, ql_i, dql_i, qf_i, dqf_i, ql_rx_i, qf_rx_i, taul_i, tauf_i, fe, fe_meas, d_fwd,
/// d_bwd, e_follower, e_leader, xil_i, xif_i. `*_rx` is the remote state as received at
/// that tick: ql_rx at the follower, qf_rx at the leader.
struct Columns {
  explicit Columns(int dof);
  int dof;
  int t, ql, dql, qf, dqf, ql_rx, qf_rx, taul, tauf, fe, fe_meas, d_fwd, d_bwd, e_follower,
      e_leader, xil, xif;  // first column of each group
  int count;
  std::vector<std::string> names;
};

/// Rows of doubles, reserved up front so that appending in the loop does not allocate.
class TrajectoryLog {
 public:
  explicit TrajectoryLog(int dof) : cols_(dof) {}
  void reserve(size_t rows) { data_.reserve(rows * static_cast<size_t>(cols_.count)); }
  /// A new zeroed row; no allocation while within the reserved size.
  double* append() {
    data_.resize(data_.size() + static_cast<size_t>(cols_.count), 0.0);
    return data_.data() + data_.size() - static_cast<size_t>(cols_.count);
  }
  size_t rows() const { return data_.size() / static_cast<size_t>(cols_.count); }
  const double* row(size_t i) const { return data_.data() + i * static_cast<size_t>(cols_.count); }
  const Columns& columns() const { return cols_; }
  /// Writes a CSV (header line, then rows with 10 significant digits). Throws on I/O errors.
  void write_csv(const std::string& path) const;

 private:
  Columns cols_;
  std::vector<double> data_;
};

/// Appends a double in shortest-roundtrip-limited form (precision significant digits).
void append_number(std::string& out, double v, int precision = 10);

}  // namespace teleop::sim
