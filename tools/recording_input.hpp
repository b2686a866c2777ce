#pragma once

// A recording (`teleop record`, run.mcap) as the input of `teleop merge` and `teleop report`
// (docs/recording.md, "Recordings as input"): decoded by mcap::read_recording and
// mcap::merge_recording, then written as `teleop merge DIR` writes a run directory.
#include <string>
#include <vector>

namespace teleop::tools {

/// A path that names a recording: a regular file whose name ends in ".mcap".
bool is_recording_path(const std::string& path);

/// Where the results of FILE.mcap go by default: FILE without ".mcap" (a folder beside it).
std::string default_recording_out(const std::string& path);

struct RecordingMergeOptions {
  std::string path;    // FILE.mcap
  std::string config;  // default: scenario.json beside FILE.mcap
  std::vector<std::string> sets;
  std::string out;  // default: default_recording_out(path)
  long pair = -1;   // -1: the recording's only pair
};

/// Writes OUT/<controller>.csv, OUT/summary.json (the `teleop sim` schema plus "runtime" from
/// the recording's status and statistics), OUT/scenario.json and, with a cutting task,
/// OUT/cut_<controller>.csv; prints the result table. Returns the exit code: 0, 2 for a bad
/// scenario or a recording the reader refuses (truncated, corrupt: the message names the
/// byte offset and what was expected there), 1 for samples that do not fit the scenario or
/// a file that cannot be written. `out_dir` is set to the folder written.
int merge_recording_file(const char* cmd, const RecordingMergeOptions& o, std::string& out_dir);

}  // namespace teleop::tools
