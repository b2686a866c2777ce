#include "teleop/mcap/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "records.hpp"

namespace teleop::mcap {

using namespace detail;

namespace {
std::string sys_error(const std::string& path, const char* what) {
  return path + ": " + what + ": " + std::strerror(errno);
}
}  // namespace

Writer::Writer(const std::string& path, const WriterOptions& options)
    : path_(path), options_(options) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw McapError(sys_error(path, "cannot create the recording"));
  zstd_ = ZSTD_createCCtx();
  if (zstd_ == nullptr) {
    ::close(fd_);
    throw McapError(path + ": zstd: cannot create a compression context");
  }
  chunk_.reserve(options_.chunk_bytes + 4096);
  emit(kMagic, sizeof kMagic);
  rec_.clear();
  const std::size_t at = begin_record(rec_, kHeader);
  put_string(rec_, options_.profile);
  put_string(rec_, options_.library);
  end_record(rec_, at);
  emit(rec_);
  flush_out();
}

Writer::~Writer() {
  if (fd_ >= 0) ::close(fd_);
  ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_));
}

void Writer::check_open(const char* what) const {
  if (closed_) throw McapError(path_ + ": " + what + " after close()");
}

void Writer::emit(const std::uint8_t* p, std::size_t n) {
  if (section_ == Section::kData) data_crc_ = crc32_update(data_crc_, p, n);
  if (section_ == Section::kSummary) summary_crc_ = crc32_update(summary_crc_, p, n);
  out_.insert(out_.end(), p, p + n);
  offset_ += n;
}

void Writer::flush_out() {
  std::size_t done = 0;
  while (done < out_.size()) {
    const ssize_t w = ::write(fd_, out_.data() + done, out_.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      // What did reach the file counts; the records it completes are the caller's to count.
      stats_.file_bytes += done;
      out_.clear();
      throw McapError(sys_error(path_, "write failed"));
    }
    done += static_cast<std::size_t>(w);
  }
  stats_.file_bytes += out_.size();
  stats_.complete_bytes = stats_.file_bytes;
  out_.clear();
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  check_open("add_schema");
  if (schemas_.size() >= 0xFFFF) throw McapError(path_ + ": more than 65535 schemas");
  close_chunk();
  schemas_.push_back({name, {encoding, data}});
  const auto id = static_cast<std::uint16_t>(schemas_.size());
  schema_record(id);
  emit(rec_);
  flush_out();
  return id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding, const Metadata& metadata) {
  check_open("add_channel");
  if (schema_id > schemas_.size()) throw McapError(path_ + ": channel with an unknown schema");
  if (channels_.size() >= 0xFFFE) throw McapError(path_ + ": more than 65534 channels");
  close_chunk();
  channels_.push_back({schema_id, topic, message_encoding, metadata, 0, {}});
  const auto id = static_cast<std::uint16_t>(channels_.size());
  channel_record(id);
  emit(rec_);
  flush_out();
  return id;
}

void Writer::schema_record(std::uint16_t id) {
  const auto& [name, rest] = schemas_[id - 1];
  rec_.clear();
  const std::size_t at = begin_record(rec_, kSchema);
  put<std::uint16_t>(rec_, id);
  put_string(rec_, name);
  put_string(rec_, rest.first);   // encoding
  put_string(rec_, rest.second);  // data: bytes, the same uint32 length prefix
  end_record(rec_, at);
}

void Writer::channel_record(std::uint16_t id) {
  const ChannelInfo& c = channels_[id - 1];
  rec_.clear();
  const std::size_t at = begin_record(rec_, kChannel);
  put<std::uint16_t>(rec_, id);
  put<std::uint16_t>(rec_, c.schema_id);
  put_string(rec_, c.topic);
  put_string(rec_, c.encoding);
  const std::size_t map_at = rec_.size();
  put<std::uint32_t>(rec_, 0);
  for (const auto& [k, v] : c.metadata) {
    put_string(rec_, k);
    put_string(rec_, v);
  }
  end_prefix32(rec_, map_at);
  end_record(rec_, at);
}

void Writer::write_message(std::uint16_t channel, std::uint32_t sequence, std::uint64_t log_time,
                           std::uint64_t publish_time, const std::uint8_t* data, std::size_t size) {
  check_open("write_message");
  if (channel == 0 || channel > channels_.size())
    throw McapError(path_ + ": message on unknown channel " + std::to_string(channel));
  ChannelInfo& c = channels_[channel - 1];
  c.index.emplace_back(log_time, chunk_.size());
  chunk_.push_back(kMessage);
  put<std::uint64_t>(chunk_, 2 + 4 + 8 + 8 + size);
  put<std::uint16_t>(chunk_, channel);
  put<std::uint32_t>(chunk_, sequence);
  put<std::uint64_t>(chunk_, log_time);
  put<std::uint64_t>(chunk_, publish_time);
  chunk_.insert(chunk_.end(), data, data + size);
  if (chunk_messages_ == 0 || log_time < chunk_start_) chunk_start_ = log_time;
  if (chunk_messages_ == 0 || log_time > chunk_end_) chunk_end_ = log_time;
  ++chunk_messages_;
  ++c.count;
  ++stats_.pending;
  if (chunk_.size() >= options_.chunk_bytes) close_chunk();
}

void Writer::close_chunk() {
  if (chunk_messages_ == 0) return;
  const std::uint32_t crc = crc32(chunk_.data(), chunk_.size());
  const std::size_t bound = ZSTD_compressBound(chunk_.size());
  if (compressed_.size() < bound) compressed_.resize(bound);
  const std::size_t n = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(zstd_), compressed_.data(), bound,
                                          chunk_.data(), chunk_.size(), options_.zstd_level);
  if (ZSTD_isError(n) != 0u) throw McapError(path_ + ": zstd: " + ZSTD_getErrorName(n));
  ChunkIndex ci{chunk_start_, chunk_end_, offset_, 0, {}, 0, n, chunk_.size()};
  write_chunk_record(n, crc);
  ci.length = offset_ - ci.offset;
  write_message_indexes(ci);
  // The ends of the records this flush writes: the chunk, then each message index.
  // (record_ends_ keeps its capacity: a chunk closed from write_message allocates nothing.)
  record_ends_.clear();
  record_ends_.push_back(ci.offset + ci.length);
  for (std::size_t i = 1; i < ci.index_offsets.size(); ++i)
    record_ends_.push_back(ci.index_offsets[i].second);
  record_ends_.push_back(ci.offset + ci.length + ci.index_length);
  chunk_indexes_.push_back(std::move(ci));
  try {
    flush_out();
  } catch (const McapError&) {
    // A full disk may cut the flush after the chunk record: its messages are then on disk
    // and readable, and what the writer reports must say so (the reader's own rule: up to
    // the last complete record).
    for (const std::uint64_t e : record_ends_)
      if (e <= stats_.file_bytes) stats_.complete_bytes = e;
    if (record_ends_.front() <= stats_.file_bytes) count_closed_chunk();
    throw;
  }
  count_closed_chunk();
}

void Writer::count_closed_chunk() {
  if (stats_.chunks == 0 || chunk_start_ < stats_.message_start)
    stats_.message_start = chunk_start_;
  if (stats_.chunks == 0 || chunk_end_ > stats_.message_end) stats_.message_end = chunk_end_;
  ++stats_.chunks;
  stats_.messages += chunk_messages_;
  stats_.pending = 0;
  chunk_.clear();
  chunk_messages_ = 0;
}

void Writer::write_chunk_record(std::size_t compressed, std::uint32_t uncompressed_crc) {
  rec_.clear();
  const std::size_t at = begin_record(rec_, kChunk);
  put<std::uint64_t>(rec_, chunk_start_);
  put<std::uint64_t>(rec_, chunk_end_);
  put<std::uint64_t>(rec_, chunk_.size());
  put<std::uint32_t>(rec_, uncompressed_crc);
  put_string(rec_, "zstd");
  put<std::uint64_t>(rec_, compressed);
  // The record's length covers the compressed records that follow the prefix.
  end_record(rec_, at);
  const std::uint64_t len = rec_.size() - at - 8 + compressed;
  for (std::size_t i = 0; i < 8; ++i) rec_[at + i] = static_cast<std::uint8_t>(len >> (8 * i));
  emit(rec_);
  emit(compressed_.data(), compressed);
}

void Writer::write_message_indexes(ChunkIndex& ci) {
  const std::uint64_t start = offset_;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    auto& index = channels_[i].index;
    if (index.empty()) continue;
    if (!std::is_sorted(index.begin(), index.end())) std::sort(index.begin(), index.end());
    const auto id = static_cast<std::uint16_t>(i + 1);
    ci.index_offsets.emplace_back(id, offset_);
    rec_.clear();
    const std::size_t at = begin_record(rec_, kMessageIndex);
    put<std::uint16_t>(rec_, id);
    put<std::uint32_t>(rec_, static_cast<std::uint32_t>(index.size() * 16));
    for (const auto& [t, off] : index) {
      put<std::uint64_t>(rec_, t);
      put<std::uint64_t>(rec_, off);
    }
    end_record(rec_, at);
    emit(rec_);
    index.clear();
  }
  ci.index_length = offset_ - start;
}

void Writer::close() {
  check_open("close");
  close_chunk();
  rec_.clear();
  const std::size_t at = begin_record(rec_, kDataEnd);
  put<std::uint32_t>(rec_, crc32_final(data_crc_));
  end_record(rec_, at);
  emit(rec_);
  section_ = Section::kSummary;
  const std::uint64_t summary_start = offset_;
  write_summary_groups();
  const std::uint64_t summary_offset_start = offset_;
  for (const auto& [op, range] : groups_) {
    rec_.clear();
    const std::size_t so = begin_record(rec_, kSummaryOffset);
    rec_.push_back(op);
    put<std::uint64_t>(rec_, range.first);
    put<std::uint64_t>(rec_, range.second);
    end_record(rec_, so);
    emit(rec_);
  }
  write_footer(summary_start, summary_offset_start);
  flush_out();
  if (::fsync(fd_) != 0 && errno != EINVAL) throw McapError(sys_error(path_, "fsync failed"));
  const int fd = fd_;
  fd_ = -1;
  closed_ = true;
  if (::close(fd) != 0) throw McapError(sys_error(path_, "close failed"));
}

void Writer::write_summary_groups() {
  auto group = [&](std::uint8_t op, auto&& write_records) {
    const std::uint64_t start = offset_;
    write_records();
    if (offset_ > start) groups_.push_back({op, {start, offset_ - start}});
  };
  group(kSchema, [&] {
    for (std::size_t i = 0; i < schemas_.size(); ++i) {
      schema_record(static_cast<std::uint16_t>(i + 1));
      emit(rec_);
    }
  });
  group(kChannel, [&] {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      channel_record(static_cast<std::uint16_t>(i + 1));
      emit(rec_);
    }
  });
  group(kStatistics, [&] { write_statistics(); });
  group(kChunkIndex, [&] {
    for (const ChunkIndex& ci : chunk_indexes_) {
      rec_.clear();
      const std::size_t at = begin_record(rec_, kChunkIndex);
      for (std::uint64_t v : {ci.start, ci.end, ci.offset, ci.length}) put<std::uint64_t>(rec_, v);
      put<std::uint32_t>(rec_, static_cast<std::uint32_t>(ci.index_offsets.size() * 10));
      for (const auto& [id, off] : ci.index_offsets) {
        put<std::uint16_t>(rec_, id);
        put<std::uint64_t>(rec_, off);
      }
      put<std::uint64_t>(rec_, ci.index_length);
      put_string(rec_, "zstd");
      put<std::uint64_t>(rec_, ci.compressed);
      put<std::uint64_t>(rec_, ci.uncompressed);
      end_record(rec_, at);
      emit(rec_);
    }
  });
}

void Writer::write_statistics() {
  rec_.clear();
  const std::size_t at = begin_record(rec_, kStatistics);
  put<std::uint64_t>(rec_, stats_.messages);
  put<std::uint16_t>(rec_, static_cast<std::uint16_t>(schemas_.size()));
  put<std::uint32_t>(rec_, static_cast<std::uint32_t>(channels_.size()));
  put<std::uint32_t>(rec_, 0);  // attachments
  put<std::uint32_t>(rec_, 0);  // metadata
  put<std::uint32_t>(rec_, stats_.chunks);
  put<std::uint64_t>(rec_, stats_.message_start);
  put<std::uint64_t>(rec_, stats_.message_end);
  const std::size_t map_at = rec_.size();
  put<std::uint32_t>(rec_, 0);
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    put<std::uint16_t>(rec_, static_cast<std::uint16_t>(i + 1));
    put<std::uint64_t>(rec_, channels_[i].count);
  }
  end_prefix32(rec_, map_at);
  end_record(rec_, at);
  emit(rec_);
}

void Writer::write_footer(std::uint64_t summary_start, std::uint64_t summary_offset_start) {
  rec_.clear();
  rec_.push_back(kFooter);
  put<std::uint64_t>(rec_, kFooterContent);
  put<std::uint64_t>(rec_, summary_start);
  put<std::uint64_t>(rec_, summary_offset_start);
  // The summary CRC covers the summary, the offsets and the footer up to this field.
  emit(rec_);
  section_ = Section::kAfter;
  rec_.clear();
  put<std::uint32_t>(rec_, crc32_final(summary_crc_));
  rec_.insert(rec_.end(), kMagic, kMagic + sizeof kMagic);
  emit(rec_);
}

}  // namespace teleop::mcap
