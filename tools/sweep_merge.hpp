#pragma once

#include <string>
#include <vector>

namespace teleop::tools::sweep {

/// Joins the results.csv of the shard directories into out/results.csv (index order) and
/// out/sweep.json; returns kExitOk. Throws InputError (exit 2) when a directory comes from
/// another spec, two disagree on a point, or points are missing (the message says which), and
/// RunError (exit 1) when --out cannot be written.
int merge_sweeps(const std::string& out, const std::vector<std::string>& dirs);

}  // namespace teleop::tools::sweep
