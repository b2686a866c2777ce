// libFuzzer target: the project's MCAP reader (teleop/mcap/mcap_reader.hpp; docs/recording.md).
// Any bytes: the reader must return (never crash, never read out of bounds) with either a
// valid file or an error that names a byte offset. A file it accepts must keep its promises:
// every message on a channel it reported, the per-channel counts adding up to the total.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "teleop/mcap/mcap_reader.hpp"

namespace {
void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_mcap: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::uint64_t delivered = 0;
  teleop::mcap::ReadResult r;
  r = teleop::mcap::read_mcap(data, size, [&](const teleop::mcap::MessageView& m) {
    ++delivered;
    require(m.size == 0 || m.data != nullptr, "a message without its bytes");
  });
  require(delivered == r.messages, "delivered messages differ from the count");
  std::uint64_t sum = 0;
  for (const auto& [id, n] : r.counts) {
    require(r.channels.count(id) == 1, "a message on a channel never defined");
    sum += n;
  }
  require(sum == r.messages, "per-channel counts do not add up");
  require(r.ok() || r.error.rfind("offset ", 0) == 0, "an error that names no offset");
  return 0;
}
