#include "teleop/env/operator_model.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace teleop::env {

ReplayReference::ReplayReference(std::vector<double> times, std::vector<Vector> values)
    : times_(std::move(times)), values_(std::move(values)) {
  if (times_.empty() || times_.size() != values_.size())
    throw std::invalid_argument("replay reference needs at least one row");
  for (size_t k = 1; k < times_.size(); ++k)
    if (!(times_[k] > times_[k - 1]))
      throw std::invalid_argument("replay reference times must increase strictly");
}

std::unique_ptr<ReplayReference> ReplayReference::from_csv(const std::string& path, int dof) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the replay CSV");
  std::string line;
  std::vector<double> times;
  std::vector<Vector> values;
  int line_no = 0;
  double last_t = 0.0;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    if (first) {
      first = false;
      // The first line is a header (t,q_ref_1,…) unless its first cell is a number.
      const std::string cell0 = line.substr(0, line.find(','));
      char* end = nullptr;
      std::strtod(cell0.c_str(), &end);
      if (end == cell0.c_str()) continue;
    }
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) {
      try {
        size_t used = 0;
        row.push_back(std::stod(cell, &used));
        if (cell.find_first_not_of(" \t\r", used) != std::string::npos) throw std::exception();
      } catch (const std::exception&) {
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": '" + cell +
                                 "' is not a number");
      }
    }
    if (static_cast<int>(row.size()) != dof + 1)
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected " +
                               std::to_string(dof + 1) + " columns (t, q_ref_1..q_ref_" +
                               std::to_string(dof) + "), got " + std::to_string(row.size()));
    if (!times.empty() && !(row[0] > last_t))
      throw std::runtime_error(path + ":" + std::to_string(line_no) +
                               ": times must increase strictly");
    last_t = row[0];
    times.push_back(row[0]);
    values.push_back(Eigen::Map<Vector>(row.data() + 1, dof));
  }
  if (times.empty()) throw std::runtime_error(path + ": no data rows");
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
