#pragma once

// The project's MCAP reader (docs/recording.md, "Reading it back"): checks a whole file
// against the specification and what mcap_writer.hpp promises, and hands every message to a
// callback. It never trusts a length: every field is bounds-checked, a chunk's size is capped
// before it is decompressed, and both CRCs are verified. The first fault ends the reading
// with an error naming the byte offset and what was expected there; the messages before it
// (for a crashed recorder: every closed chunk) have been delivered.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "teleop/mcap/mcap_writer.hpp"

namespace teleop::mcap {

struct SchemaInfo {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
struct ChannelRecord {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  Metadata metadata;
};
struct MessageView {
  std::uint16_t channel = 0;
  const ChannelRecord* channel_record = nullptr;  // its Channel record (valid while reading)
  const SchemaInfo* schema = nullptr;             // the channel's schema, nullptr for none
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;  // ns
  const std::uint8_t* data = nullptr;            // valid during the callback only
  std::size_t size = 0;
};

struct ReadResult {
  std::string profile, library;  // Header
  std::map<std::uint16_t, SchemaInfo> schemas;
  std::map<std::uint16_t, ChannelRecord> channels;
  std::map<std::uint16_t, std::uint64_t> counts;  // messages delivered per channel
  std::uint64_t messages = 0;
  std::uint32_t chunks = 0;
  bool summary = false;  // the summary was present, its CRC and Statistics matched the data
  /// Bytes from the start up to the end of the last complete data-section record read (the
  /// file's size for a valid file): what follows it was lost or is at fault.
  std::uint64_t complete_bytes = 0;
  /// Empty for a complete, valid file; else "offset N: expected ..., <found>".
  std::string error;
  bool ok() const noexcept { return error.empty(); }
};

/// Largest decompressed chunk the reader accepts (the writer's chunks are ~1 MiB).
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{256} << 20;

using MessageFn = std::function<void(const MessageView&)>;

/// Reads the file image `data[0, size)`. Never throws for anything in the bytes; on_message
/// may be empty.
ReadResult read_mcap(const std::uint8_t* data, std::size_t size, const MessageFn& on_message);

/// read_regular_file + read_mcap; a file that cannot be read gives error "<path>: <reason>".
ReadResult read_mcap_file(const std::string& path, const MessageFn& on_message);

}  // namespace teleop::mcap
