#include "teleop/util/numeric_csv.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "teleop/util/error.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::util {

std::string csv_error(const std::string& path, int line, const std::string& message) {
  return path + ":" + std::to_string(line) + ": " + message;
}

std::vector<NumericCsvRow> read_numeric_csv(const std::string& path, const std::string& what) {
  std::istringstream in(read_regular_file(path, what, kMaxConfigFileBytes));
  std::vector<NumericCsvRow> rows;
  std::string line;
  int line_no = 0;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    if (first) {
      first = false;
      // A header (t,q_ref_1,… or t,delay) unless its first cell is a number.
      const std::string cell0 = line.substr(0, line.find(','));
      char* end = nullptr;
      std::strtod(cell0.c_str(), &end);
      if (end == cell0.c_str()) continue;
    }
    NumericCsvRow row;
    row.line = line_no;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      bool ok = true;
      double v = 0.0;
      try {
        size_t used = 0;
        v = std::stod(cell, &used);
        ok = cell.find_first_not_of(" \t\r", used) == std::string::npos && std::isfinite(v);
      } catch (const std::exception&) {
        ok = false;
      }
      if (!ok) throw InputError(csv_error(path, line_no, "'" + cell + "' is not a finite number"));
      row.values.push_back(v);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace teleop::util
