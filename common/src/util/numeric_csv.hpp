#pragma once

#include <string>
#include <vector>

namespace teleop::util {

struct NumericCsvRow {
  int line = 0;                // 1-based line number in the file, for error messages
  std::vector<double> values;  // the row's cells
};

/// Reads a CSV file of numbers (replay references, delay traces): empty lines and lines
/// starting with '#' are skipped, the first line is a header unless its first cell is a
/// number, every other cell must be a finite number. Throws InputError (exit 2)
/// "path:line: 'cell' is not a finite number", or read_regular_file's error for a path that
/// is not a regular file of at most kMaxConfigFileBytes.
std::vector<NumericCsvRow> read_numeric_csv(const std::string& path, const std::string& what);

/// "path:line: message", for the callers' own checks on the rows.
std::string csv_error(const std::string& path, int line, const std::string& message);

}  // namespace teleop::util
