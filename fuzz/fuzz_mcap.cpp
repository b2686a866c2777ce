// libFuzzer target: the project's MCAP reader (teleop/mcap/mcap_reader.hpp; docs/recording.md)
// and the decoding of a recording into run logs behind `teleop report/merge FILE.mcap`
// (teleop/mcap/mcap_run_logs.hpp). Any bytes: the reader must return (never crash, never read
// out of bounds) with either a valid file or an error that names a byte offset. A file it
// accepts must keep its promises: every message on a channel it reported, the per-channel
// counts adding up to the total. The decoding then throws only McapError (naming the
// offset, or the channel, message and byte) or RunLogError, and the same bytes as one CDR
// StateSample decode or name the byte at fault.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/mcap/mcap_reader.hpp"
#include "teleop/mcap/mcap_run_logs.hpp"

namespace {
void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_mcap: %s\n", what);
    std::abort();
  }
}

// The paper's scenario, shortened so that a merge of any recording is quick.
const teleop::config::Scenario& scenario() {
  static const teleop::config::Scenario s =
      teleop::config::load_scenario(TELEOP_SOURCE_DIR "/config/paper.json", {"duration=0.05"});
  return s;
}

void decode(const std::uint8_t* data, std::size_t size) {
  teleop::mcap::StateMessage m;
  std::string why;
  if (!teleop::mcap::decode_state_message(data, size, m, why))
    require(why.rfind("byte ", 0) == 0 || why.rfind("q, qd", 0) == 0,
            "a CDR error that names no byte");
  try {
    const teleop::mcap::Recording r = teleop::mcap::read_recording(data, size, "fuzz", -1);
    std::vector<std::string> warnings;
    teleop::mcap::recording_runtime_json(r, warnings);
    const teleop::io::MergedLogs logs = teleop::mcap::merge_recording(r, scenario());
    require(logs.log.rows() > 0, "a merge without rows");
  } catch (const teleop::mcap::McapError& e) {
    const std::string w = e.what();
    require(w.rfind("fuzz: ", 0) == 0, "a recording error that does not name the file");
  } catch (const teleop::io::RunLogError&) {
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
  require(r.complete_bytes <= size, "complete_bytes beyond the file");
  decode(data, size);
  return 0;
}
