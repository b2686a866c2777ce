#pragma once
// `teleop run`'s results step: what the programs left on disk turned into the `teleop sim`
// outputs (io/run_logs.hpp), per pair, and the result table.
#include "run_plan.hpp"

namespace teleop::tools {

/// Merges each pair's logs into <controller>.csv, summary.json (with "runtime"),
/// prints the result table (print_run_result), and with several pairs one DIR/summary.json
/// over all; `wall` = the real run time (s). False if a pair has no complete results.
bool write_run_outputs(const RunPlan& plan, bool quiet, double wall);

}  // namespace teleop::tools
