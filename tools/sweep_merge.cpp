// `teleop sweep merge`: the partial tables of a sharded sweep (--shard K/N) as one
// (docs/sweep.md, "Many machines").
#include "sweep_merge.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>

#include "sweep_table.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/util/error.hpp"
#include "teleop/util/exit_codes.hpp"

namespace teleop::tools::sweep {
namespace {

namespace fs = std::filesystem;

struct MergeError : InputError {
  using InputError::InputError;
};

nlohmann::json read_info(const std::string& dir) {
  std::ifstream in(dir + "/sweep.json");
  if (!in) throw MergeError(dir + ": no sweep.json (not a sweep directory)");
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw MergeError(dir + "/sweep.json: " + e.what());
  }
}

/// The rows of every directory, checked to come from the first one's spec and to agree.
std::map<long, std::string> gather(const std::vector<std::string>& dirs, nlohmann::json& first) {
  std::map<long, std::string> rows;
  for (const std::string& dir : dirs) {
    const nlohmann::json info = read_info(dir);
    if (first.is_null()) first = info;
    if (info.value("spec_hash", "") != first.value("spec_hash", "") ||
        info.value("points", -1L) != first.value("points", -1L))
      throw MergeError(dir + ": from another spec (spec_hash " + info.value("spec_hash", "?") +
                       ", " + dirs.front() + " has " + first.value("spec_hash", "?") + ")");
    long dropped = 0;
    std::map<long, std::string> part;
    try {
      part = read_rows(dir + "/results.csv", first.value("header", ""), dropped);
    } catch (const std::runtime_error& e) {
      throw MergeError(e.what());
    }
    for (auto& [index, row] : part) {
      const auto [it, fresh] = rows.emplace(index, row);
      if (!fresh && it->second != row)
        throw MergeError(dir + ": point " + std::to_string(index) +
                         " differs from the same point in another directory");
    }
  }
  return rows;
}

void check_complete(const std::map<long, std::string>& rows, long points) {
  std::string missing;
  long n_missing = 0;
  for (long i = 0; i < points; ++i)
    if (!rows.count(i) && ++n_missing <= 10)
      missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (n_missing)
    throw MergeError("missing " + std::to_string(n_missing) + " of " + std::to_string(points) +
                     " points (index " + missing + (n_missing > 10 ? ", ..." : "") +
                     "): run or --resume their shards");
}

}  // namespace

int merge_sweeps(const std::string& out, const std::vector<std::string>& dirs) {
  nlohmann::json info;
  std::map<long, std::string> rows;
  rows = gather(dirs, info);  // throws MergeError (exit 2)
  check_complete(rows, info.value("points", 0L));
  try {
    fs::create_directories(out);
    write_table(out + "/results.csv", info.value("header", ""), rows);
    info["shard"] = "1/1";
    info["merged_from"] = dirs;
    info["points_done"] = rows.size();
    info["state"] = "complete";
    io::write_json(out + "/sweep.json", info);
  } catch (const std::exception& e) {
    throw RunError("--out " + out + ": " + e.what());
  }
  std::cout << "teleop sweep merge: " << rows.size() << " points from " << dirs.size()
            << " directories into " << out << "/results.csv\n";
  return kExitOk;
}

}  // namespace teleop::tools::sweep
