#pragma once

// The run logs moved to the io layer (teleop/io/run_logs.hpp, namespace teleop::io) so that
// `teleop merge` and the CSV fuzzer link no DDS. This header keeps the old path and names
// for the code that still spells them; new code includes teleop/io/run_logs.hpp.

#include "teleop/io/run_logs.hpp"

namespace teleop::runtime {

using io::add_cut_metrics;
using io::CsvTable;
using io::merge_run_logs;
using io::MergedLogs;
using io::read_csv_table;
using io::run_controller_summary;
using io::run_summary_json;
using io::RunLogError;
using io::RunResults;
using io::runtime_summary_json;
using io::write_run_results;

}  // namespace teleop::runtime
