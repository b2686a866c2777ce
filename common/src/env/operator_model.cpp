#include "teleop/env/operator_model.hpp"

#include <cmath>
#include <stdexcept>

#include "teleop/util/error.hpp"
#include "teleop/util/numeric_csv.hpp"

namespace teleop::env {

void SineReference::eval_grid(double t0, double step, int count, double* out) noexcept {
  if (step != grid_step_) {
    grid_step_ = step;
    rot_s_ = std::sin(omega_ * step);
    rot_c_ = std::cos(omega_ * step);
  }
  const Eigen::Index n = offset_.size();
  double s, c;
  trig_.eval(omega_ * t0, s, c);
  for (int j = 0; j < count; ++j) {
    double* row = out + static_cast<long>(j) * n;
    for (Eigen::Index i = 0; i < n; ++i) row[i] = offset_[i] + amplitude_[i] * s;
    const double s_next = s * rot_c_ + c * rot_s_;
    c = c * rot_c_ - s * rot_s_;
    s = s_next;
  }
}

ReplayReference::ReplayReference(std::vector<double> times, std::vector<Vector> values)
    : times_(std::move(times)), values_(std::move(values)) {
  if (times_.empty() || times_.size() != values_.size())
    throw InputError("replay reference needs at least one row");
  for (size_t k = 1; k < times_.size(); ++k)
    if (!(times_[k] > times_[k - 1]))
      throw InputError("replay reference times must increase strictly");
}

std::unique_ptr<ReplayReference> ReplayReference::from_csv(const std::string& path, int dof) {
  std::vector<double> times;
  std::vector<Vector> values;
  for (const util::NumericCsvRow& r : util::read_numeric_csv(path, "replay CSV")) {
    const std::vector<double>& row = r.values;
    if (static_cast<int>(row.size()) != dof + 1)
      throw InputError(util::csv_error(path, r.line,
                                       "expected " + std::to_string(dof + 1) +
                                           " columns (t, q_ref_1..q_ref_" + std::to_string(dof) +
                                           "), got " + std::to_string(row.size())));
    if (!times.empty() && !(row[0] > times.back()))
      throw InputError(util::csv_error(path, r.line, "times must increase strictly"));
    times.push_back(row[0]);
    values.push_back(Eigen::Map<const Vector>(row.data() + 1, dof));
  }
  if (times.empty()) throw InputError(path + ": no data rows");
  return std::make_unique<ReplayReference>(std::move(times), std::move(values));
}

void ReplayReference::eval(double t, double* out) noexcept {
  Eigen::Map<Vector> q_ref(out, dof());
  const size_t n = times_.size();
  if (n == 1 || t <= times_.front()) {
    q_ref = values_.front();
    return;
  }
  if (t >= times_.back()) {
    q_ref = values_.back();
    return;
  }
  if (cursor_ + 1 >= n || t < times_[cursor_]) cursor_ = 0;
  while (times_[cursor_ + 1] < t) ++cursor_;
  const double a = (t - times_[cursor_]) / (times_[cursor_ + 1] - times_[cursor_]);
  q_ref = (1.0 - a) * values_[cursor_] + a * values_[cursor_ + 1];
}

}  // namespace teleop::env
