// The MCAP writer and the project's reader (docs/recording.md): a round trip through the
// file, the spec's fixed bytes, every truncation and corruption found with the offset named,
// write_message allocation-free once warm, and the CDR layout of ROS 2's Fast CDR.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "alloc_counter.hpp"
#include "teleop/mcap/cdr_writer.hpp"
#include "teleop/mcap/mcap_reader.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::mcap::ReadResult;
using teleop::mcap::Writer;
using teleop::mcap::WriterOptions;
using Bytes = std::vector<std::uint8_t>;

std::string temp_path(const char* name) {
  return (fs::temp_directory_path() /
          (std::string("teleop_mcap_") + std::to_string(getpid()) + "_" + name))
      .string();
}

Bytes slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(f), {});
}

ReadResult read(const Bytes& b, std::vector<teleop::mcap::MessageView>* out = nullptr,
                std::vector<Bytes>* payloads = nullptr) {
  return teleop::mcap::read_mcap(b.data(), b.size(), [&](const teleop::mcap::MessageView& m) {
    if (out) out->push_back(m);
    if (payloads) payloads->emplace_back(m.data, m.data + m.size);
  });
}

Bytes payload(int i) {
  Bytes p(8 + i % 13);
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = static_cast<std::uint8_t>(i * 7 + k);
  return p;
}

/// Two channels, n messages alternating between them, small chunks (several per file).
std::string write_file(const char* name, int n, bool close = true) {
  const std::string path = temp_path(name);
  WriterOptions o;
  o.profile = "ros2";
  o.chunk_bytes = 512;
  Writer w(path, o);
  const auto s = w.add_schema("pkg/msg/A", "ros2msg", "int32 x\n");
  const auto a = w.add_channel(s, "/a", "cdr", {{"k", "v"}});
  const auto b = w.add_channel(s, "/b", "cdr");
  for (int i = 0; i < n; ++i) {
    const Bytes p = payload(i);
    w.write_message(i % 2 ? b : a, static_cast<std::uint32_t>(i), 1000 + i, 900 + i, p.data(),
                    p.size());
  }
  if (close) w.close();
  return path;
}

TEST(Mcap, RoundTripKeepsEveryMessageAndTheSummaryMatches) {
  const std::string path = write_file("roundtrip.mcap", 200);
  std::vector<teleop::mcap::MessageView> msgs;
  std::vector<Bytes> data;
  const ReadResult r = read(slurp(path), &msgs, &data);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_TRUE(r.summary);
  EXPECT_EQ(r.profile, "ros2");
  EXPECT_GT(r.chunks, 3u);
  ASSERT_EQ(msgs.size(), 200u);
  EXPECT_EQ(r.counts.at(1), 100u);
  EXPECT_EQ(r.counts.at(2), 100u);
  for (int i = 0; i < 200; ++i) {
    EXPECT_EQ(msgs[i].channel, i % 2 ? 2 : 1);
    EXPECT_EQ(msgs[i].log_time, 1000u + i);
    EXPECT_EQ(msgs[i].publish_time, 900u + i);
    EXPECT_EQ(data[i], payload(i));
  }
  ASSERT_EQ(r.channels.at(1).metadata.size(), 1u);
  EXPECT_EQ(r.channels.at(1).metadata[0].second, "v");
  EXPECT_EQ(r.schemas.at(1).data, "int32 x\n");
  fs::remove(path);
}

TEST(Mcap, FileStartsWithMagicAndHeaderAndEndsWithFooterAndMagic) {
  const std::string path = write_file("layout.mcap", 3);
  const Bytes b = slurp(path);
  const std::uint8_t magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  ASSERT_GT(b.size(), 60u);
  EXPECT_EQ(std::memcmp(b.data(), magic, 8), 0);
  EXPECT_EQ(b[8], 0x01);  // Header
  EXPECT_EQ(std::memcmp(b.data() + b.size() - 8, magic, 8), 0);
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(b[footer], 0x02);
  EXPECT_EQ(b[footer + 1], 20);  // content length, little endian
  std::uint64_t summary_start = 0;
  std::memcpy(&summary_start, b.data() + footer + 9, 8);
  ASSERT_LT(summary_start, footer);
  EXPECT_EQ(b[summary_start - 13], 0x0F);  // DataEnd (1 + 8 + 4 bytes) just before it
  EXPECT_EQ(b[summary_start], 0x03);       // the summary opens with the Schema group
  fs::remove(path);
}

TEST(Mcap, EveryTruncationIsReportedWithAnOffsetAndNeverCrashes) {
  const std::string path = write_file("truncate.mcap", 40);
  const Bytes b = slurp(path);
  for (std::size_t n = 0; n < b.size(); ++n) {
    const Bytes prefix(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
    const ReadResult r = read(prefix);
    ASSERT_FALSE(r.ok()) << "a prefix of " << n << " of " << b.size() << " bytes was accepted";
    EXPECT_EQ(r.error.rfind("offset ", 0), 0u) << r.error;
    EXPECT_LE(r.messages, 40u);
  }
  fs::remove(path);
}

TEST(Mcap, EverySingleByteCorruptionIsFound) {
  // Both CRCs, the magic and the footer's checks cover every byte of the file.
  const std::string path = write_file("corrupt.mcap", 12);
  const Bytes b = slurp(path);
  for (std::size_t i = 0; i < b.size(); ++i) {
    Bytes c = b;
    c[i] ^= 0x20;
    const ReadResult r = read(c);
    ASSERT_FALSE(r.ok()) << "a flipped byte at " << i << " of " << b.size() << " went unseen";
    EXPECT_EQ(r.error.rfind("offset ", 0), 0u) << r.error;
  }
  fs::remove(path);
}

TEST(Mcap, AKilledWriterLeavesEveryClosedChunkReadable) {
  const std::string path = temp_path("crash.mcap");
  std::uint64_t on_disk = 0;
  {
    WriterOptions o;
    o.chunk_bytes = 1 << 20;
    Writer w(path, o);
    const auto ch = w.add_channel(0, "/x", "cdr");
    const Bytes p = payload(1);
    for (int i = 0; i < 30; ++i) w.write_message(ch, i, 10 + i, 10 + i, p.data(), p.size());
    w.close_chunk();
    for (int i = 30; i < 35; ++i) w.write_message(ch, i, 10 + i, 10 + i, p.data(), p.size());
    w.close_chunk();
    for (int i = 35; i < 40; ++i) w.write_message(ch, i, 10 + i, 10 + i, p.data(), p.size());
    on_disk = w.stats().messages;
    EXPECT_EQ(w.stats().pending, 5u);
  }  // destroyed without close(): what a kill leaves
  EXPECT_EQ(on_disk, 35u);
  const ReadResult r = read(slurp(path));
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("truncated"), std::string::npos) << r.error;
  EXPECT_EQ(r.messages, 35u);
  EXPECT_EQ(r.chunks, 2u);
  fs::remove(path);
}

TEST(Mcap, ADirectoryAsPathIsAnErrorNamingIt) {
  const std::string dir = fs::temp_directory_path().string();
  try {
    Writer w(dir, WriterOptions{});
    FAIL() << "opened a directory";
  } catch (const teleop::mcap::McapError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir + ": ", 0), 0u) << e.what();
  }
  const ReadResult r = teleop::mcap::read_mcap_file(dir, {});
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find(dir), std::string::npos) << r.error;
}

TEST(Mcap, WriteMessageAllocatesNothingOnceChunksAreWarm) {
  const std::string path = temp_path("alloc.mcap");
  WriterOptions o;
  o.chunk_bytes = 4096;
  Writer w(path, o);
  const auto ch = w.add_channel(0, "/x", "cdr");
  const Bytes p = payload(3);
  auto burst = [&](int base) {
    for (int i = 0; i < 2000; ++i) w.write_message(ch, i, base + i, base + i, p.data(), p.size());
    w.close_chunk();
  };
  burst(0);  // buffers and the chunk index vector reach their size...
  burst(10000);
  teleop::testing::g_allocations = 0;
  teleop::testing::g_counting = true;
  // 60 messages of 42 bytes stay within one chunk (closing one appends its index entry).
  for (int i = 0; i < 60; ++i) w.write_message(ch, i, 20000 + i, 20000 + i, p.data(), p.size());
  teleop::testing::g_counting = false;
  EXPECT_EQ(teleop::testing::g_allocations.load(), 0);
  w.close();
  EXPECT_TRUE(teleop::mcap::read_mcap_file(path, {}).ok());
  fs::remove(path);
}

TEST(Cdr, AlignsEachPrimitiveToItsSizeAfterTheEncapsulationHeader) {
  std::uint8_t buf[64];
  teleop::mcap::CdrWriter w(buf, sizeof buf);
  w.u8(7);        // offset 0 (after the header)
  w.u64(0x0102);  // padded to 8
  w.u8(1);        // 16
  const double q[1] = {1.5};
  w.f64_sequence(q, 1);  // count at 20, the double padded to 24
  w.string("ab");        // length at 32, "ab\0" at 36
  ASSERT_EQ(w.size(), 4u + 39u);
  const std::uint8_t head[4] = {0, 1, 0, 0};
  EXPECT_EQ(std::memcmp(buf, head, 4), 0);
  EXPECT_EQ(buf[4 + 0], 7);
  EXPECT_EQ(buf[4 + 8], 0x02);
  EXPECT_EQ(buf[4 + 9], 0x01);
  EXPECT_EQ(buf[4 + 16], 1);
  EXPECT_EQ(buf[4 + 20], 1);  // sequence count
  double d = 0;
  std::memcpy(&d, buf + 4 + 24, 8);
  EXPECT_EQ(d, 1.5);
  EXPECT_EQ(buf[4 + 32], 3);  // string length with its NUL
  EXPECT_EQ(std::memcmp(buf + 4 + 36, "ab", 3), 0);
  teleop::mcap::CdrWriter small(buf, 8);
  small.u64(1);
  EXPECT_EQ(small.size(), 0u);  // did not fit: nothing valid
}

}  // namespace
