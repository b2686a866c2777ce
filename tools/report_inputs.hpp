#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "teleop/util/error.hpp"

// What `teleop report` reads from a run directory (the output of `teleop sim --out DIR`),
// validated up front so that a bad directory fails with a message naming the file instead
// of with an obscure gnuplot error halfway through the figures.
namespace teleop::tools {

/// Bad input in the run directory; what() names the offending file.
class ReportInputError : public InputError {
 public:
  using InputError::InputError;
};

/// One controller's CSV, with the 1-based column numbers (gnuplot counts from 1) of the
/// series the figures need.
struct ControllerRun {
  std::string name;      // key in summary.json "controllers"
  std::string csv_name;  // file name inside the run directory: <name>.csv
  int dof = 0;
  int t = 0;
  std::vector<int> ql, qf;  // per joint
  int e_follower = 0, e_leader = 0;
  // From summary.json, shown in the panel titles when present.
  std::optional<double> rms_tracking_error;
  std::optional<double> final_energy_error;
  // The cutting task (docs/simulation.md §7), from summary.json's "cut" when present.
  std::optional<double> fraction_cut, longest_gap;
  std::optional<int> contact_losses;
};

struct RunDirectory {
  std::filesystem::path dir;
  std::string scenario;             // empty when summary.json has none
  std::optional<double> duration;   // s
  std::vector<ControllerRun> runs;  // the paper's controller order, then any others by name
  /// Every run has a cut_<name>.csv (a cutting task): the figure of the cut is drawn too.
  bool cut = false;
};

/// Reads DIR/summary.json and the header of every listed DIR/<controller>.csv.
/// Throws ReportInputError on a missing directory or file, a malformed summary, or a CSV
/// header lacking the columns the figures use.
RunDirectory load_run_directory(const std::filesystem::path& dir);

}  // namespace teleop::tools
