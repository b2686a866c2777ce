#pragma once

// The MCAP record layout (https://mcap.dev/spec): opcodes and the little-endian primitives
// (integers, uint32-prefixed strings and byte strings), shared by the writer and the reader.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace teleop::mcap::detail {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// Footer content: summary_start, summary_offset_start (uint64), summary_crc (uint32).
inline constexpr std::size_t kFooterContent = 20;
/// Opcode, length and footer content, then the trailing magic.
inline constexpr std::size_t kFooterRecord = 1 + 8 + kFooterContent;

template <class T>
inline void put(std::vector<std::uint8_t>& b, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i)
    b.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
}
inline void put_string(std::vector<std::uint8_t>& b, const std::string& s) {
  put<std::uint32_t>(b, static_cast<std::uint32_t>(s.size()));
  b.insert(b.end(), s.begin(), s.end());
}

/// Starts a record: the opcode and a length to patch with end_record(). Returns where the
/// length sits.
inline std::size_t begin_record(std::vector<std::uint8_t>& b, Op op) {
  b.push_back(op);
  const std::size_t at = b.size();
  put<std::uint64_t>(b, 0);
  return at;
}
inline void end_record(std::vector<std::uint8_t>& b, std::size_t at) {
  const std::uint64_t len = b.size() - at - 8;
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(len >> (8 * i));
}
/// Patches a uint32 byte-length prefix (maps, arrays) that starts at `at`.
inline void end_prefix32(std::vector<std::uint8_t>& b, std::size_t at) {
  const std::uint64_t len = b.size() - at - 4;
  for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(len >> (8 * i));
}

/// CRC-32 (ISO-HDLC, the one of zlib and of the MCAP spec): crc32_update over the bytes with
/// the state starting at 0xFFFFFFFF, crc32_final to finish.
std::uint32_t crc32_update(std::uint32_t state, const std::uint8_t* p, std::size_t n) noexcept;
inline std::uint32_t crc32_final(std::uint32_t state) noexcept { return state ^ 0xFFFFFFFFu; }
inline std::uint32_t crc32(const std::uint8_t* p, std::size_t n) noexcept {
  return crc32_final(crc32_update(0xFFFFFFFFu, p, n));
}

}  // namespace teleop::mcap::detail
