#include "sweep_run.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <thread>

#include "sweep_table.hpp"
#include "teleop/io/summary.hpp"
#include "teleop/util/error.hpp"
#include "teleop/util/exit_codes.hpp"

#ifndef TELEOP_VERSION
#define TELEOP_VERSION "unknown"
#endif

namespace teleop::tools::sweep {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// The table shared by the workers: each finished row is appended and flushed at once, so
/// that an interrupted sweep leaves whole rows only.
struct Table {
  std::FILE* file = nullptr;
  std::mutex mutex;
  std::atomic<long> done{0};
  void append(const std::string& row) {
    std::lock_guard<std::mutex> lock(mutex);
    std::fputs((row + "\n").c_str(), file);
    std::fflush(file);
    done.fetch_add(1);
  }
};

void print_progress(long done, long total, double elapsed, bool tty) {
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
  std::fprintf(stderr, "%s  %ld/%ld points (%.1f%%), %.1f points/s, ETA %.0f s%s", tty ? "\r" : "",
               done, total, total ? 100.0 * done / total : 100.0, rate, eta, tty ? "   " : "\n");
}

/// The pending points on `jobs` threads; the calling thread prints the progress line.
void run_pool(const Spec& spec, const std::vector<long>& pending, size_t jobs, Table& table,
              const std::atomic<bool>& stop, bool quiet) {
  std::atomic<size_t> next{0};
  std::atomic<size_t> running{jobs};
  auto worker = [&] {
    for (size_t i; !stop.load() && (i = next.fetch_add(1)) < pending.size();) {
      bool interrupted = false;
      const std::string row = evaluate_point(spec, pending[i], &stop, interrupted);
      if (!interrupted) table.append(row);
    }
    running.fetch_sub(1);
  };
  std::vector<std::thread> pool;
  for (size_t j = 0; j < jobs; ++j) pool.emplace_back(worker);
  const bool tty = isatty(STDERR_FILENO);
  const auto start = Clock::now();
  auto last = start;
  const long total = static_cast<long>(pending.size());
  while (running.load() > 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const auto now = Clock::now();
    if (!quiet && now - last > std::chrono::milliseconds(tty ? 500 : 5000)) {
      print_progress(table.done.load(), total, std::chrono::duration<double>(now - start).count(),
                     tty);
      last = now;
    }
  }
  for (auto& t : pool) t.join();
  if (!quiet) {
    print_progress(table.done.load(), total,
                   std::chrono::duration<double>(Clock::now() - start).count(), tty);
    if (tty) std::fprintf(stderr, "\n");
  }
}

}  // namespace

namespace {

long shard_size(const Spec& spec, const RunOptions& o) {
  const long n = spec.points();
  return n / o.shard_n + (n % o.shard_n >= o.shard_k ? 1 : 0);
}

/// --out holds something a sweep will not write over: the message says what (exit 2).
struct OutRefused : InputError {
  using InputError::InputError;
};

/// The rows kept from an earlier run of this spec and shard (--resume), or a fresh table.
/// Throws OutRefused when the directory holds another sweep.
void prepare_table(const Spec& spec, const RunOptions& o, std::map<long, std::string>& rows) {
  const std::string path = o.out + "/results.csv";
  if (!fs::exists(path)) {
    write_table(path, header(spec), rows);
    return;
  }
  if (!o.resume)
    throw OutRefused(path + " exists: --resume continues that sweep, or choose another --out");
  nlohmann::json old;
  try {
    std::ifstream in(o.out + "/sweep.json");
    old = nlohmann::json::parse(in);
  } catch (const std::exception&) {
    throw OutRefused("--resume: " + o.out + "/sweep.json missing or unreadable");
  }
  const std::string shard = std::to_string(o.shard_k) + "/" + std::to_string(o.shard_n);
  if (old.value("spec_hash", "") != spec.hash || old.value("shard", "") != shard)
    throw OutRefused("--resume: " + o.out + " holds another sweep (spec_hash " +
                     old.value("spec_hash", "?") + ", shard " + old.value("shard", "?") +
                     "; this one " + spec.hash + ", " + shard + ")");
  long dropped = 0;
  rows = read_rows(path, header(spec), dropped);
  write_table(path, header(spec), rows);
  if (!o.quiet)
    std::fprintf(stderr, "teleop sweep: --resume: %zu point(s) kept, %ld partial line(s) dropped\n",
                 rows.size(), dropped);
}

std::vector<long> pending_points(const Spec& spec, const RunOptions& o,
                                 const std::map<long, std::string>& rows) {
  std::vector<long> pending;
  for (long i = o.shard_k - 1; i < spec.points(); i += o.shard_n)
    if (!rows.count(i)) pending.push_back(i);
  return pending;
}

}  // namespace

void parse_shard(const std::string& text, long& k, long& n) {
  char* end = nullptr;
  k = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '/')
    throw InputError("expected K/N, e.g. 2/4, got '" + text + "'");
  const char* rest = end + 1;
  n = std::strtol(rest, &end, 10);
  if (end == rest || *end != '\0' || n < 1 || n > 100000 || k < 1 || k > n)
    throw InputError("expected K/N with 1 <= K <= N <= 100000, got '" + text + "'");
}

nlohmann::json sweep_json(const Spec& spec, const RunOptions& o) {
  nlohmann::json j;
  j["spec_file"] = fs::absolute(spec.file).lexically_normal().string();
  j["spec"] = spec.doc;
  j["spec_hash"] = spec.hash;
  j["base_file"] = fs::absolute(spec.base_file).lexically_normal().string();
  j["points"] = spec.points();
  j["shard"] = std::to_string(o.shard_k) + "/" + std::to_string(o.shard_n);
  j["header"] = header(spec);
  j["controllers"] = spec.controllers;
  j["versions"] = {{"teleop", TELEOP_VERSION},
                   {"compiler", __VERSION__},
                   {"json", std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                                std::to_string(NLOHMANN_JSON_VERSION_MINOR)}};
  return j;
}

int run_sweep(const Spec& spec, const RunOptions& o, const std::atomic<bool>& stop) {
  std::map<long, std::string> rows;
  try {
    fs::create_directories(o.out);
    prepare_table(spec, o, rows);
  } catch (const OutRefused&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError("--out " + o.out + ": " + e.what());
  }
  const std::vector<long> pending = pending_points(spec, o, rows);
  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const size_t jobs = std::max<size_t>(
      1, std::min<size_t>(pending.size(), o.jobs > 0 ? static_cast<size_t>(o.jobs) : hw));
  nlohmann::json info = sweep_json(spec, o);
  info["jobs"] = jobs;
  info["started_utc"] = utc_now();
  info["state"] = "running";
  io::write_json(o.out + "/sweep.json", info);
  if (!o.quiet)
    std::fprintf(stderr,
                 "teleop sweep: %ld point(s) in shard %ld/%ld, %zu to run on %zu thread(s)\n",
                 shard_size(spec, o), o.shard_k, o.shard_n, pending.size(), jobs);
  Table table;
  table.file = std::fopen((o.out + "/results.csv").c_str(), "ab");
  if (!table.file) throw RunError(o.out + "/results.csv: cannot append");
  const auto start = Clock::now();
  run_pool(spec, pending, jobs, table, stop, o.quiet);
  std::fclose(table.file);
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  long dropped = 0;
  rows = read_rows(o.out + "/results.csv", header(spec), dropped);
  const bool complete = static_cast<long>(rows.size()) == shard_size(spec, o);
  if (complete) write_table(o.out + "/results.csv", header(spec), rows);  // index order
  info["finished_utc"] = utc_now();
  info["wall_s"] = wall;
  info["points_run"] = table.done.load();
  info["points_per_s"] = wall > 0 ? static_cast<double>(table.done.load()) / wall : 0.0;
  info["points_done"] = rows.size();
  info["state"] = complete ? "complete" : "interrupted";
  io::write_json(o.out + "/sweep.json", info);
  if (!o.quiet)
    std::fprintf(stderr, "teleop sweep: %ld point(s) in %.2f s; %s/results.csv %s\n",
                 table.done.load(), wall, o.out.c_str(),
                 complete ? "complete" : "partial (--resume continues)");
  return complete ? kExitOk : kExitInterrupted;
}

}  // namespace teleop::tools::sweep
