#pragma once

#include <algorithm>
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

/// Rows of doubles. reserve() allocates and zero-fills the storage up front, so that
/// appending in the loop neither allocates nor takes a page fault on fresh memory (a run
/// of the paper scenario writes 6.5 MB of rows; faulting them in during the loop cost
/// about a quarter of its time on the benchmark machine, docs/results.md).
class TrajectoryLog {
 public:
  explicit TrajectoryLog(int dof) : cols_(dof) {}
  void reserve(size_t rows) {
    if (rows * width() > data_.size()) data_.resize(rows * width(), 0.0);
  }
  /// A new zeroed row; no allocation while within the reserved size.
  double* append() {
    if ((rows_ + 1) * width() > data_.size())
      data_.resize(std::max<size_t>(2 * data_.size(), (rows_ + 1) * width()), 0.0);
    return data_.data() + rows_++ * width();
  }
  size_t rows() const { return rows_; }
  const double* row(size_t i) const { return data_.data() + i * width(); }
  const Columns& columns() const { return cols_; }
  /// Writes a CSV (header line, then rows with 10 significant digits). Throws on I/O errors.
  void write_csv(const std::string& path) const;

 private:
  size_t width() const { return static_cast<size_t>(cols_.count); }
  Columns cols_;
  std::vector<double> data_;  // capacity rows × width, zero-filled
  size_t rows_ = 0;
};

/// Appends a double in shortest-roundtrip-limited form (precision significant digits).
void append_number(std::string& out, double v, int precision = 10);

}  // namespace teleop::sim
