#include "csv_log_writer.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>

#include "teleop/sim/trajectory_log.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {

CsvLogWriter::CsvLogWriter(const std::string& path, const std::vector<std::string>& columns,
                           std::size_t queue_rows)
    : path_(path), ncols_(columns.size()), queue_(queue_rows) {
  if (ncols_ == 0 || ncols_ > kMaxColumns)
    throw RunError(path + ": a log row needs 1.." + std::to_string(kMaxColumns) + " columns, got " +
                   std::to_string(ncols_));
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) throw RunError(path + ": " + std::strerror(errno));
  std::string header;
  for (std::size_t i = 0; i < ncols_; ++i) {
    if (i) header += ',';
    header += columns[i];
  }
  header += '\n';
  std::fputs(header.c_str(), file_);
  thread_ = std::thread([this] { run(); });
}

CsvLogWriter::~CsvLogWriter() { close(); }

CsvLogWriter::Row* CsvLogWriter::begin_row() noexcept {
  Row* r = queue_.begin_push();
  if (r == nullptr) dropped_.fetch_add(1, std::memory_order_relaxed);
  return r;
}

bool CsvLogWriter::write_available(std::string& buf) {
  bool any = false;
  while (const Row* r = queue_.front()) {
    buf.clear();
    for (std::size_t i = 0; i < ncols_; ++i) {
      if (i) buf += ',';
      sim::append_number(buf, (*r)[i]);
    }
    buf += '\n';
    queue_.pop();
    if (std::fwrite(buf.data(), 1, buf.size(), file_) != buf.size() && error_.empty())
      error_ = path_ + ": write failed: " + std::strerror(errno);
    written_.fetch_add(1, std::memory_order_relaxed);
    any = true;
  }
  return any;
}

void CsvLogWriter::run() {
  std::string buf;
  buf.reserve(4096);
  // Poll every 20 ms: 20 rows per wake-up at 1 kHz, and the tick never signals anyone.
  while (!stop_.load(std::memory_order_acquire)) {
    if (!write_available(buf)) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  write_available(buf);  // everything committed before stop
}

bool CsvLogWriter::close() {
  if (closed_) return error_.empty();
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  if (std::fflush(file_) != 0 && error_.empty())
    error_ = path_ + ": flush failed: " + std::strerror(errno);
  if (std::fclose(file_) != 0 && error_.empty())
    error_ = path_ + ": close failed: " + std::strerror(errno);
  file_ = nullptr;
  return error_.empty();
}

}  // namespace teleop::runtime
