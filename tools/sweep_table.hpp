#pragma once

#include <atomic>
#include <map>
#include <string>

#include "sweep_spec.hpp"

// results.csv of a sweep (docs/sweep.md §2): one row per point, in index order
// once the sweep is complete.
namespace teleop::tools::sweep {

/// The header line (no newline): index, controller, the axes, the verdict, the metrics.
std::string header(const Spec& spec);
/// Runs one point and returns its row (no newline). interrupted: *stop ended the run, the
/// row is not a result. A point whose axes combine into a bad scenario gets the verdict
/// "invalid" with the error.
std::string evaluate_point(const Spec& spec, long index, const std::atomic<bool>* stop,
                           bool& interrupted);

/// Rows by index from a results.csv with this header. A last line without its newline (a
/// killed writer) and a line with another number of cells are dropped and counted.
/// Throws InputError (exit 2) when the file has another header.
std::map<long, std::string> read_rows(const std::string& path, const std::string& header,
                                      long& dropped);
/// Writes the table in index order: into path.tmp, then renamed over path.
void write_table(const std::string& path, const std::string& header,
                 const std::map<long, std::string>& rows);

}  // namespace teleop::tools::sweep
