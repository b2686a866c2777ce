#include "teleop/mcap/mcap_reader.hpp"

#include <zstd.h>

#include <cstdio>
#include <cstring>
#include <set>

#include "records.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::mcap {

using namespace detail;

namespace {

/// A fault in the file: where and what was expected (ReadResult::error).
struct Fault {
  std::string text;
};

std::string hex(unsigned v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%02X", v);
  return b;
}

/// Bounds-checked little-endian reading of n bytes whose byte 0 is at offset `base` of the
/// file (or, with a non-empty `where`, of a decompressed chunk that `where` names).
class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n, std::size_t base = 0, std::string where = {})
      : p_(p), n_(n), base_(base), where_(std::move(where)) {}
  std::size_t pos() const noexcept { return base_ + pos_; }
  std::size_t left() const noexcept { return n_ - pos_; }
  bool done() const noexcept { return pos_ == n_; }
  [[noreturn]] void fail(std::size_t at, const std::string& expected) const {
    throw Fault{"offset " + std::to_string(at) + where_ + ": expected " + expected};
  }
  void need(std::size_t k, const std::string& what) const {
    if (left() < k)
      fail(pos(),
           what + " (" + std::to_string(k) + " bytes), only " + std::to_string(left()) + " left");
  }
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= std::uint64_t{p_[pos_ + i]} << (8 * i);
    pos_ += sizeof(T);
    return static_cast<T>(v);
  }
  std::string string(const char* what) {
    const auto len = get<std::uint32_t>(what);
    return {reinterpret_cast<const char*>(take(len, what)), len};
  }
  const std::uint8_t* take(std::uint64_t k, const char* what) {
    need(static_cast<std::size_t>(std::min<std::uint64_t>(k, SIZE_MAX)), what);
    const std::uint8_t* q = p_ + pos_;
    pos_ += static_cast<std::size_t>(k);
    return q;
  }
  /// The next k bytes as a cursor of their own (a record's content, a map).
  Cursor sub(std::uint64_t k, const char* what) {
    const std::size_t at = pos();
    const std::uint8_t* q = take(k, what);
    return {q, static_cast<std::size_t>(k), at, where_};
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, pos_ = 0, base_;
  std::string where_;
};

struct Record {
  std::uint8_t op;
  std::size_t start;  // offset of the opcode
  Cursor body;
};

Record next_record(Cursor& c) {
  const std::size_t start = c.pos();
  const auto op = c.get<std::uint8_t>("a record opcode");
  const auto len = c.get<std::uint64_t>("a record length");
  if (len > c.left())
    c.fail(start, "a record (opcode " + hex(op) + ") of " + std::to_string(len) +
                      " content bytes, only " + std::to_string(c.left()) +
                      " follow (truncated or corrupt)");
  return {op, start, c.sub(len, "record content")};
}

Metadata read_string_map(Cursor& c, const char* what) {
  Cursor m = c.sub(c.get<std::uint32_t>(what), what);
  Metadata out;
  while (!m.done()) {
    std::string k = m.string("a map key");
    out.emplace_back(std::move(k), m.string("a map value"));
  }
  return out;
}

SchemaInfo read_schema(Cursor& b) {
  SchemaInfo s;
  s.id = b.get<std::uint16_t>("Schema.id");
  s.name = b.string("Schema.name");
  s.encoding = b.string("Schema.encoding");
  s.data = b.string("Schema.data");
  return s;
}

ChannelRecord read_channel(Cursor& b) {
  ChannelRecord c;
  c.id = b.get<std::uint16_t>("Channel.id");
  c.schema_id = b.get<std::uint16_t>("Channel.schema_id");
  c.topic = b.string("Channel.topic");
  c.message_encoding = b.string("Channel.message_encoding");
  c.metadata = read_string_map(b, "Channel.metadata");
  return c;
}

bool same(const ChannelRecord& a, const ChannelRecord& b) {
  return a.schema_id == b.schema_id && a.topic == b.topic &&
         a.message_encoding == b.message_encoding && a.metadata == b.metadata;
}

bool same(const SchemaInfo& a, const SchemaInfo& b) {
  return a.name == b.name && a.encoding == b.encoding && a.data == b.data;
}

/// One pass over a file image; faults are thrown as Fault and end the reading.
class Reader {
 public:
  Reader(const std::uint8_t* d, std::size_t n, const MessageFn& fn, ReadResult& r)
      : d_(d), n_(n), fn_(fn), r_(r) {}
  void run() {
    Cursor file(d_, n_);
    const std::uint8_t* m = file.take(sizeof kMagic, "the MCAP magic");
    if (std::memcmp(m, kMagic, sizeof kMagic) != 0) file.fail(0, "the MCAP magic \\x89MCAP0\\r\\n");
    Record h = next_record(file);
    if (h.op != kHeader) file.fail(h.start, "the Header record (opcode 0x01), found " + hex(h.op));
    r_.profile = h.body.string("Header.profile");
    r_.library = h.body.string("Header.library");
    const std::size_t data_end = data_section(file);
    r_.complete_bytes = data_end;
    footer_and_summary(data_end);
    r_.complete_bytes = n_;
  }

 private:
  /// The records up to DataEnd; returns the offset just after DataEnd.
  std::size_t data_section(Cursor& file) {
    for (;;) {
      if (file.done())
        file.fail(file.pos(),
                  "a DataEnd record, the summary and the Footer; the file ends here "
                  "(truncated: the writer did not close it)");
      r_.complete_bytes = file.pos();
      Record rec = next_record(file);
      switch (rec.op) {
        case kDataEnd: {
          const auto crc = rec.body.get<std::uint32_t>("DataEnd.data_section_crc");
          if (crc != 0 && crc != crc32(d_, rec.start))
            file.fail(rec.start, "data section CRC " + std::to_string(crc) +
                                     " (DataEnd), the "
                                     "bytes before it have CRC " +
                                     std::to_string(crc32(d_, rec.start)));
          return file.pos();
        }
        case kChunk:
          chunk(rec);
          break;
        case kHeader:
        case kFooter:
          file.fail(rec.start, "a data section record, found " + hex(rec.op));
        case kMessageIndex:
          break;  // the reader walks the chunks themselves
        default:
          content_record(rec, 0, UINT64_MAX);
      }
    }
  }

  /// Schema, Channel, Message in the data section or in a chunk; other records are skipped
  /// (the spec's rule for unknown opcodes).
  void content_record(Record& rec, std::uint64_t t0, std::uint64_t t1) {
    if (rec.op == kSchema) {
      SchemaInfo s = read_schema(rec.body);
      if (s.id == 0) rec.body.fail(rec.start, "a Schema id > 0");
      r_.schemas[s.id] = std::move(s);
    } else if (rec.op == kChannel) {
      ChannelRecord c = read_channel(rec.body);
      if (c.schema_id != 0 && r_.schemas.count(c.schema_id) == 0)
        rec.body.fail(rec.start, "a Channel whose schema " + std::to_string(c.schema_id) +
                                     " was defined before it");
      r_.channels[c.id] = std::move(c);
    } else if (rec.op == kMessage) {
      message(rec, t0, t1);
    }
  }

  void message(Record& rec, std::uint64_t t0, std::uint64_t t1) {
    MessageView m;
    m.channel = rec.body.get<std::uint16_t>("Message.channel_id");
    m.sequence = rec.body.get<std::uint32_t>("Message.sequence");
    m.log_time = rec.body.get<std::uint64_t>("Message.log_time");
    m.publish_time = rec.body.get<std::uint64_t>("Message.publish_time");
    m.size = rec.body.left();
    m.data = rec.body.take(m.size, "Message.data");
    if (r_.channels.count(m.channel) == 0)
      rec.body.fail(rec.start, "a Message on a channel defined before it, found channel " +
                                   std::to_string(m.channel));
    if (m.log_time < t0 || m.log_time > t1)
      rec.body.fail(rec.start,
                    "a Message log_time within its chunk's [message_start_time, "
                    "message_end_time], found " +
                        std::to_string(m.log_time));
    const auto ch = r_.channels.find(m.channel);
    m.channel_record = &ch->second;
    const auto sc = r_.schemas.find(ch->second.schema_id);
    m.schema = sc == r_.schemas.end() ? nullptr : &sc->second;
    ++r_.counts[m.channel];
    ++r_.messages;
    if (fn_) fn_(m);
  }

  void chunk(Record& rec) {
    Cursor& b = rec.body;
    const auto t0 = b.get<std::uint64_t>("Chunk.message_start_time");
    const auto t1 = b.get<std::uint64_t>("Chunk.message_end_time");
    const auto size = b.get<std::uint64_t>("Chunk.uncompressed_size");
    const auto crc = b.get<std::uint32_t>("Chunk.uncompressed_crc");
    const std::string compression = b.string("Chunk.compression");
    const auto len = b.get<std::uint64_t>("Chunk.records length");
    const std::size_t at = b.pos();
    const std::uint8_t* p = b.take(len, "Chunk.records");
    if (t0 > t1) b.fail(rec.start, "Chunk.message_start_time <= message_end_time");
    if (size > kMaxChunkBytes)
      b.fail(rec.start, "a chunk of at most " + std::to_string(kMaxChunkBytes) +
                            " uncompressed bytes, found " + std::to_string(size));
    const std::uint8_t* records = p;
    if (compression == "zstd") {
      // A frame that states its size (this writer's do) must state the chunk's; one written
      // by a streaming compressor may leave it unknown, and is then bounded by the buffer.
      const unsigned long long declared = ZSTD_getFrameContentSize(p, len);
      if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != size)
        b.fail(at, "a zstd frame of " + std::to_string(size) + " bytes (Chunk.uncompressed_size)");
      buf_.resize(size);
      const std::size_t got = ZSTD_decompress(buf_.data(), size, p, len);
      if (ZSTD_isError(got) != 0u || got != size)
        b.fail(at, "zstd data that decompresses to " + std::to_string(size) + " bytes" +
                       (ZSTD_isError(got) != 0u ? std::string(": ") + ZSTD_getErrorName(got) : ""));
      records = buf_.data();
    } else if (compression.empty()) {
      if (len != size) b.fail(at, "uncompressed records of Chunk.uncompressed_size bytes");
    } else {
      b.fail(rec.start, "Chunk.compression \"zstd\" or \"\", found \"" + compression + "\"");
    }
    if (crc != 0 && crc32(records, size) != crc)
      b.fail(rec.start, "Chunk.uncompressed_crc " + std::to_string(crc) + ", the records have " +
                            std::to_string(crc32(records, size)));
    chunk_offsets_.insert(rec.start);
    Cursor inner(records, size, 0,
                 " in the records of the chunk at offset " + std::to_string(rec.start));
    while (!inner.done()) {
      Record r = next_record(inner);
      if (r.op != kSchema && r.op != kChannel && r.op != kMessage)
        inner.fail(r.start, "a Schema, Channel or Message record, found " + hex(r.op));
      content_record(r, t0, t1);
    }
    ++r_.chunks;
  }

  void footer_and_summary(std::size_t data_end) {
    Cursor file(d_, n_);
    if (n_ < data_end + kFooterRecord + sizeof kMagic)
      file.fail(data_end,
                "the Footer and the trailing magic after the data section; the file "
                "ends at " +
                    std::to_string(n_) + " (truncated)");
    const std::size_t footer = n_ - sizeof kMagic - kFooterRecord;
    if (std::memcmp(d_ + n_ - sizeof kMagic, kMagic, sizeof kMagic) != 0)
      file.fail(n_ - sizeof kMagic, "the trailing MCAP magic (truncated or corrupt)");
    Cursor f(d_ + footer, kFooterRecord, footer);
    if (f.get<std::uint8_t>("Footer opcode") != kFooter ||
        f.get<std::uint64_t>("Footer length") != kFooterContent)
      file.fail(footer, "the Footer record (opcode 0x02, 20 content bytes)");
    const auto s0 = f.get<std::uint64_t>("Footer.summary_start");
    const auto so = f.get<std::uint64_t>("Footer.summary_offset_start");
    const auto crc = f.get<std::uint32_t>("Footer.summary_crc");
    if (s0 == 0 && so == 0) {
      if (footer != data_end) file.fail(data_end, "the Footer (the file has no summary)");
      return;
    }
    if (s0 != data_end || so < s0 || so > footer)
      file.fail(footer,
                "Footer.summary_start = " + std::to_string(data_end) +
                    " (after DataEnd) <= summary_offset_start <= " + std::to_string(footer));
    const std::size_t crc_end = footer + 1 + 8 + 16;
    if (crc != 0 && crc != crc32(d_ + s0, crc_end - s0))
      file.fail(footer, "Footer.summary_crc " + std::to_string(crc) + ", the summary has " +
                            std::to_string(crc32(d_ + s0, crc_end - s0)));
    Cursor summary(d_ + s0, so - s0, s0);
    while (!summary.done()) summary_record(summary);
    Cursor offsets(d_ + so, footer - so, so);
    while (!offsets.done()) {
      Record rec = next_record(offsets);
      if (rec.op != kSummaryOffset)
        offsets.fail(rec.start, "a SummaryOffset record, found " + hex(rec.op));
      rec.body.get<std::uint8_t>("SummaryOffset.group_opcode");
      const auto g0 = rec.body.get<std::uint64_t>("SummaryOffset.group_start");
      const auto gl = rec.body.get<std::uint64_t>("SummaryOffset.group_length");
      if (g0 < s0 || gl > so - s0 || g0 + gl > so)
        offsets.fail(rec.start, "a SummaryOffset group inside the summary section");
    }
    check_statistics(summary);
  }

  void summary_record(Cursor& summary) {
    Record rec = next_record(summary);
    if (rec.op == kSchema) {
      const SchemaInfo s = read_schema(rec.body);
      auto it = r_.schemas.find(s.id);
      if (it == r_.schemas.end() || !same(it->second, s))
        summary.fail(rec.start,
                     "a summary Schema equal to the data section's schema " + std::to_string(s.id));
    } else if (rec.op == kChannel) {
      const ChannelRecord c = read_channel(rec.body);
      auto it = r_.channels.find(c.id);
      if (it == r_.channels.end() || !same(it->second, c))
        summary.fail(rec.start, "a summary Channel equal to the data section's channel " +
                                    std::to_string(c.id));
    } else if (rec.op == kStatistics) {
      statistics(rec);
    } else if (rec.op == kChunkIndex) {
      rec.body.get<std::uint64_t>("ChunkIndex.message_start_time");
      rec.body.get<std::uint64_t>("ChunkIndex.message_end_time");
      const auto off = rec.body.get<std::uint64_t>("ChunkIndex.chunk_start_offset");
      if (chunk_offsets_.count(off) == 0)
        summary.fail(rec.start, "a ChunkIndex whose chunk_start_offset is a Chunk, found " +
                                    std::to_string(off));
      ++chunk_indexes_;
    }
  }

  void statistics(Record& rec) {
    Cursor& b = rec.body;
    stats_seen_ = true;
    stats_at_ = rec.start;
    stats_messages_ = b.get<std::uint64_t>("Statistics.message_count");
    b.get<std::uint16_t>("Statistics.schema_count");
    b.get<std::uint32_t>("Statistics.channel_count");
    b.get<std::uint32_t>("Statistics.attachment_count");
    b.get<std::uint32_t>("Statistics.metadata_count");
    stats_chunks_ = b.get<std::uint32_t>("Statistics.chunk_count");
    b.get<std::uint64_t>("Statistics.message_start_time");
    b.get<std::uint64_t>("Statistics.message_end_time");
    Cursor m = b.sub(b.get<std::uint32_t>("Statistics.channel_message_counts"),
                     "Statistics.channel_message_counts");
    while (!m.done()) {
      const auto id = m.get<std::uint16_t>("a channel id");
      stats_counts_[id] = m.get<std::uint64_t>("a message count");
    }
  }

  void check_statistics(const Cursor& summary) {
    if (!stats_seen_) return;  // optional in the spec: nothing to compare
    auto count = [&](std::uint16_t id) {
      auto it = r_.counts.find(id);
      return it == r_.counts.end() ? std::uint64_t{0} : it->second;
    };
    bool counts_match = stats_messages_ == r_.messages && stats_chunks_ == r_.chunks;
    for (const auto& [id, n] : stats_counts_) counts_match = counts_match && count(id) == n;
    for (const auto& [id, n] : r_.counts) counts_match = counts_match && stats_counts_[id] == n;
    if (!counts_match)
      summary.fail(stats_at_,
                   "Statistics equal to the data section (" + std::to_string(r_.messages) +
                       " messages in " + std::to_string(r_.chunks) + " chunks), found " +
                       std::to_string(stats_messages_) + " in " + std::to_string(stats_chunks_));
    if (chunk_indexes_ != r_.chunks)
      summary.fail(stats_at_, "one ChunkIndex per chunk (" + std::to_string(r_.chunks) +
                                  "), found " + std::to_string(chunk_indexes_));
    r_.summary = true;
  }

  const std::uint8_t* d_;
  std::size_t n_;
  const MessageFn& fn_;
  ReadResult& r_;
  std::vector<std::uint8_t> buf_;  // a decompressed chunk
  std::set<std::size_t> chunk_offsets_;
  std::uint32_t chunk_indexes_ = 0;
  bool stats_seen_ = false;
  std::size_t stats_at_ = 0;
  std::uint64_t stats_messages_ = 0;
  std::uint32_t stats_chunks_ = 0;
  std::map<std::uint16_t, std::uint64_t> stats_counts_;
};

}  // namespace

ReadResult read_mcap(const std::uint8_t* data, std::size_t size, const MessageFn& on_message) {
  ReadResult r;
  try {
    Reader(data, size, on_message, r).run();
  } catch (const Fault& f) {
    r.error = f.text;
  }
  return r;
}

ReadResult read_mcap_file(const std::string& path, const MessageFn& on_message) {
  std::string bytes;
  try {
    bytes = util::read_regular_file(path, "recording", util::kMaxLogFileBytes);
  } catch (const std::exception& e) {
    ReadResult r;
    r.error = e.what();
    return r;
  }
  return read_mcap(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), on_message);
}

}  // namespace teleop::mcap
