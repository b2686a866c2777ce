#pragma once

// An MCAP writer written from the specification (https://mcap.dev/spec, major version 0;
// docs/recording.md): magic, Header, Schema and Channel records in the data section,
// messages in zstd-compressed Chunks each followed by its MessageIndex records, DataEnd with
// the data section's CRC-32, a summary section (Schema, Channel, Statistics, ChunkIndex
// records), SummaryOffset records and a Footer with the summary's CRC-32.
//
// Allocation-conscious: the chunk, its compressed copy and the per-channel message indexes are
// buffers kept between chunks, so once they have grown write_message() allocates nothing
// (closing a chunk appends its entry to the chunk index: one allocation per chunk).
// A chunk reaches the file when it is closed (by size in write_message, or by the caller's
// close_chunk()); what a killed process leaves is readable up to the last closed chunk.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "teleop/util/error.hpp"

namespace teleop::mcap {

/// A file that cannot be written, or a reader's complaint about a file (mcap_reader.hpp).
/// what() names the file or the byte offset. A run failure: exit 1 (util/error.hpp).
class McapError : public RunError {
 public:
  using RunError::RunError;
};

struct WriterOptions {
  std::string profile;                // Header.profile, e.g. "ros2"
  std::string library = "teleop";     // Header.library
  std::size_t chunk_bytes = 1 << 20;  // a chunk is closed when its records exceed this
  int zstd_level = 3;
};

/// What the writer has written so far (Statistics record; docs/recording.md).
struct WriterStats {
  std::uint64_t messages = 0;  // in closed chunks (on disk)
  std::uint64_t pending = 0;   // in the open chunk (lost if the process dies now)
  std::uint32_t chunks = 0;
  std::uint64_t file_bytes = 0;  // written to the file
  // The file's bytes up to the end of its last complete record: what a reader can use after
  // a failed write (a full disk) left a record half written; file_bytes otherwise.
  std::uint64_t complete_bytes = 0;
  std::uint64_t message_start = 0, message_end = 0;  // log_time range (ns), closed chunks
};

using Metadata = std::vector<std::pair<std::string, std::string>>;

class Writer {
 public:
  /// Creates (or truncates) path and writes the magic and the Header. Throws McapError
  /// "<path>: <reason>" when it cannot be opened or written.
  Writer(const std::string& path, const WriterOptions& options);
  /// Without close(): the open chunk is lost and the file has no summary, like a crash
  /// (readable up to the last closed chunk). The descriptor is closed.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Schema ids start at 1 (0 means "no schema"). Closes the open chunk first, so that the
  /// record precedes every message that uses it in the data section.
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding, const Metadata& metadata = {});
  /// log_time and publish_time in ns since the epoch. Throws McapError for an unknown
  /// channel or a write failure.
  void write_message(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, const std::uint8_t* data, std::size_t size);
  /// Compresses the open chunk and writes it and its MessageIndex records (nothing if empty).
  void close_chunk();
  /// close_chunk(), DataEnd, the summary, the summary offsets, the Footer and the magic;
  /// fsync and close. Throws McapError on a write failure. Calling it twice is an error.
  void close();
  const WriterStats& stats() const noexcept { return stats_; }
  const std::string& path() const noexcept { return path_; }

 private:
  void count_closed_chunk();  // the open chunk's messages are on disk: count them, start anew
  struct ChunkIndex {
    std::uint64_t start, end, offset, length;  // log_time range (ns); the Chunk record's place
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;  // channel → offset
    std::uint64_t index_length, compressed, uncompressed;
  };
  struct ChannelInfo {
    std::uint16_t schema_id;
    std::string topic, encoding;
    Metadata metadata;
    std::uint64_t count = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> index;  // (log_time, offset in chunk)
  };
  enum class Section { kData, kSummary, kAfter };
  void emit(const std::uint8_t* p, std::size_t n);
  void emit(const std::vector<std::uint8_t>& b) { emit(b.data(), b.size()); }
  void flush_out();
  void write_chunk_record(std::size_t compressed, std::uint32_t uncompressed_crc);
  void write_message_indexes(ChunkIndex& ci);
  void schema_record(std::uint16_t id);   // into rec_
  void channel_record(std::uint16_t id);  // into rec_
  void write_summary_groups();
  void write_statistics();
  void write_footer(std::uint64_t summary_start, std::uint64_t summary_offset_start);
  void check_open(const char* what) const;

  std::string path_;
  WriterOptions options_;
  int fd_ = -1;
  std::uint64_t offset_ = 0;  // bytes emitted (file offset of the next byte)
  Section section_ = Section::kData;
  std::uint32_t data_crc_ = 0xFFFFFFFFu;     // running CRC-32 state of the data section
  std::uint32_t summary_crc_ = 0xFFFFFFFFu;  // ... of the summary through the footer's offsets
  void* zstd_ = nullptr;                     // ZSTD_CCtx, kept between chunks
  std::vector<std::uint8_t> rec_;            // scratch record
  // Summary groups (first opcode, start, length) for the SummaryOffset records.
  std::vector<std::pair<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>>> groups_;
  std::vector<std::uint8_t> out_;           // records waiting for write(2)
  std::vector<std::uint64_t> record_ends_;  // of the records of the flush close_chunk makes
  std::vector<std::uint8_t> chunk_, compressed_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0, chunk_messages_ = 0;
  std::vector<std::pair<std::string, std::pair<std::string, std::string>>> schemas_;
  std::vector<ChannelInfo> channels_;  // id = index + 1
  std::vector<ChunkIndex> chunk_indexes_;
  WriterStats stats_;
  bool closed_ = false;
};

}  // namespace teleop::mcap
