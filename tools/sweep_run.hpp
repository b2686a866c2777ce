#pragma once

#include <atomic>
#include <nlohmann/json.hpp>
#include <string>

#include "sweep_spec.hpp"

// Running a sweep's points on a pool of threads in this process (docs/sweep.md).
namespace teleop::tools::sweep {

struct RunOptions {
  std::string out;                // the sweep directory
  int jobs = 0;                   // 0: one per core
  bool resume = false;            // keep the rows of results.csv
  long shard_k = 1, shard_n = 1;  // run the points with index % n == k − 1
  bool quiet = false;
};

/// "K/N" with 1 ≤ K ≤ N ≤ 100000; throws InputError (exit 2) with the reason.
void parse_shard(const std::string& text, long& k, long& n);
/// The sweep.json of a run: the spec, the versions, the shard, the times and the state.
nlohmann::json sweep_json(const Spec& spec, const RunOptions& o);
/// Runs the sweep; the exit code (kExitInterrupted after a Ctrl-C: the rows written are
/// whole, --resume continues). Throws InputError (exit 2) when --out cannot be used (it holds
/// another sweep, or results.csv without --resume), RunError (exit 1) on a write failure.
int run_sweep(const Spec& spec, const RunOptions& o, const std::atomic<bool>& stop);

}  // namespace teleop::tools::sweep
