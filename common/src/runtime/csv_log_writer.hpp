#pragma once

// The endpoints' CSV log: the tick hands each row to a writer thread through a bounded
// lock-free queue and never touches the file (docs/conventions.md, "Real-time code"). close()
// drains every queued row to disk, so a stop on SIGINT/SIGTERM loses nothing that was
// handed over.

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "teleop/util/spsc_ring.hpp"

namespace teleop::runtime {

class CsvLogWriter {
 public:
  static constexpr std::size_t kMaxColumns = 192;
  using Row = std::array<double, kMaxColumns>;

  /// Opens path (throws RunError if it cannot) and writes the header.
  /// queue_rows: rows the queue holds (at 1 kHz, 8192 is 8 s of slack for a slow disk).
  CsvLogWriter(const std::string& path, const std::vector<std::string>& columns,
               std::size_t queue_rows = 8192);
  ~CsvLogWriter();
  CsvLogWriter(const CsvLogWriter&) = delete;
  CsvLogWriter& operator=(const CsvLogWriter&) = delete;

  /// Tick side: the row to fill (first columns().size() entries), or nullptr if the queue
  /// is full (the row is then counted as dropped). Call commit() after filling.
  Row* begin_row() noexcept;
  void commit() noexcept { queue_.commit(); }

  /// Stops the thread after it wrote every committed row; flushes and closes the file.
  /// Returns false on an I/O error (also reported by error()).
  bool close();
  std::uint64_t rows_written() const noexcept { return written_.load(); }
  std::uint64_t rows_dropped() const noexcept { return dropped_.load(); }
  const std::string& error() const noexcept { return error_; }

 private:
  void run();
  bool write_available(std::string& buf);

  std::string path_;
  std::size_t ncols_;
  std::FILE* file_ = nullptr;
  util::SpscRing<Row> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0}, dropped_{0};
  std::string error_;
  bool closed_ = false;
  std::thread thread_;
};

}  // namespace teleop::runtime
