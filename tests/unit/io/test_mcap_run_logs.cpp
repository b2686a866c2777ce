// A recording as run logs (mcap/mcap_run_logs.hpp; docs/recording.md, "Recordings as input"):
// synthetic recordings written with the recorder's own encoder (runtime::encode_cdr) and the
// MCAP writer, decoded and merged: the rows hold the samples' states and the echoed remote
// states, the measured delays are the endpoints', the missing ticks are warned about, and a
// truncated file or a message that is not its schema is an error naming where.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "teleop/mcap/mcap_run_logs.hpp"
#include "teleop/mcap/mcap_writer.hpp"
#include "teleop/runtime/ros2_messages.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace teleop;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

transport::WireState state(std::uint8_t role, std::int64_t seq, std::int64_t echo) {
  transport::WireState s;
  s.role = role;
  s.seq = seq;
  s.mode = 1;
  s.t_send_ns = 1'000'000'000 + seq * 1'000'000 + role * 1000;
  s.echo_seq = echo;
  s.echo_t_send_ns = echo >= 0 ? 1'000'000'000 + echo * 1'000'000 + (1 - role) * 1000 : 0;
  s.echo_hold_ns = echo >= 0 ? 300'000 : 0;
  s.n_joints = 2;
  s.n_force = 1;
  for (int j = 0; j < 2; ++j) {
    s.q[j] = 0.01 * static_cast<double>(seq) + j + role * 10;
    s.qd[j] = 0.5 + j + role;
    s.tau[j] = -0.25 * j - role;
    s.wave[j] = 0.125 * j - 0.5 * role + 1e-3 * static_cast<double>(seq);
  }
  s.energy = 0.25 + 1e-4 * static_cast<double>(seq);
  s.force[0] = role == 1 ? 3.5 + 0.001 * static_cast<double>(seq) : 0.0;
  return s;
}

/// A recording of pair 0: leader and follower ticks 0..last, each echoing the other's sample
/// `lag` ticks back, minus the ticks in `skip_*`; then the "stopped" samples.
struct Synthetic {
  std::int64_t last = 40, lag = 3;
  std::vector<std::int64_t> skip_leader, skip_follower;
  bool close = true;

  void write(const std::string& path) const {
    mcap::Writer w(path, {"ros2", "test"});
    const auto st = w.add_schema(runtime::kStateSampleType.name, "ros2msg",
                                 runtime::kStateSampleType.definition);
    std::uint16_t ch[2];
    for (int role = 0; role < 2; ++role)
      ch[role] =
          w.add_channel(st, role == 0 ? "/l" : "/f", "cdr",
                        {{"dds_topic", role == 0 ? "teleop/leader/state" : "teleop/follower/state"},
                         {"dds_partition", "teleop-pair-0"}});
    std::uint8_t buf[runtime::kMaxCdrBytes];
    std::uint32_t seq[2] = {0, 0};
    for (std::int64_t k = 0; k <= last + 1; ++k)
      for (int role = 0; role < 2; ++role) {
        const auto& skip = role == 0 ? skip_leader : skip_follower;
        if (std::find(skip.begin(), skip.end(), k) != skip.end()) continue;
        transport::WireState s =
            state(static_cast<std::uint8_t>(role), k, k - lag >= 0 ? k - lag : -1);
        if (k == last + 1) s.mode = 3;  // the goodbye sample after the last tick
        const std::size_t n = runtime::encode_cdr(s, buf, sizeof buf);
        const auto t = static_cast<std::uint64_t>(s.t_send_ns);
        w.write_message(ch[role], seq[role]++, t, t, buf, n);
      }
    if (close)
      w.close();
    else
      w.close_chunk();
  }
};

config::Scenario scenario(double duration) {
  return config::load_scenario(kPaper, {"duration=" + std::to_string(duration)});
}

TEST(McapRunLogs, StateMessageDecodesWhatTheRecorderEncodes) {
  const transport::WireState s = state(1, 17, 12);
  std::uint8_t buf[runtime::kMaxCdrBytes];
  const std::size_t n = runtime::encode_cdr(s, buf, sizeof buf);
  mcap::StateMessage m;
  std::string why;
  ASSERT_TRUE(mcap::decode_state_message(buf, n, m, why)) << why;
  EXPECT_EQ(m.wire_version, transport::kWireVersion);
  EXPECT_EQ(m.role, 1);
  EXPECT_EQ(m.seq, 17);
  EXPECT_EQ(m.t_send_ns, s.t_send_ns);
  EXPECT_EQ(m.echo_seq, 12);
  EXPECT_EQ(m.echo_t_send_ns, s.echo_t_send_ns);
  EXPECT_EQ(m.echo_hold_ns, s.echo_hold_ns);
  EXPECT_EQ(m.joints, 2u);
  EXPECT_EQ(m.forces, 1u);
  for (int j = 0; j < 2; ++j) {
    EXPECT_EQ(m.q[j], s.q[j]);
    EXPECT_EQ(m.qd[j], s.qd[j]);
    EXPECT_EQ(m.tau[j], s.tau[j]);
    EXPECT_EQ(m.wave[j], s.wave[j]);
  }
  EXPECT_EQ(m.force[0], s.force[0]);
  EXPECT_EQ(m.energy, s.energy);
  // Every shorter message is an error naming a byte; a longer one too.
  for (std::size_t cut = 0; cut < n; ++cut) {
    EXPECT_FALSE(mcap::decode_state_message(buf, cut, m, why)) << cut;
    EXPECT_EQ(why.rfind("byte ", 0), 0u) << why;
  }
  EXPECT_FALSE(mcap::decode_state_message(buf, n + 1, m, why));
  EXPECT_EQ(why, "byte " + std::to_string(n) + ": expected the end of the message");
  buf[8] = 1;  // another layout's number (the layout before read its role byte here)
  EXPECT_FALSE(mcap::decode_state_message(buf, n, m, why));
  EXPECT_EQ(why, "byte 8: expected StateSample.wire_version 2, found 1");
  buf[8] = 2;
  buf[0] = 0x01;  // big-endian encapsulation: not what the recorder writes
  EXPECT_FALSE(mcap::decode_state_message(buf, n, m, why));
  EXPECT_EQ(why, "byte 0: expected the CDR little-endian encapsulation header 00 01 00 00");
}

TEST(McapRunLogs, RowsHoldTheSamplesAndTheEchoedRemoteStates) {
  teleop::testing::TempDir dir;
  const std::string path = (dir.path() / "rec.mcap").string();
  Synthetic{}.write(path);
  const config::Scenario s = scenario(0.04);  // ticks 0..40
  const mcap::Recording r = mcap::read_recording(path, -1);
  EXPECT_EQ(r.pairs, std::vector<std::uint32_t>{0});
  EXPECT_EQ(r.pair.leader.size(), 41u);  // the stopped sample 41 left out
  const io::MergedLogs m = mcap::merge_recording(r, s);
  EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  ASSERT_EQ(m.log.rows(), 41u);
  EXPECT_EQ(m.first_tick, 0);
  EXPECT_EQ(m.last_tick, 40);
  EXPECT_EQ(m.leader_modes[1], 41);
  const sim::Columns& c = m.log.columns();
  for (std::int64_t k : {0, 2, 3, 25, 40}) {
    const double* row = m.log.row(static_cast<std::size_t>(k));
    const transport::WireState l = state(0, k, k - 3), f = state(1, k, k - 3);
    EXPECT_DOUBLE_EQ(row[c.t], 0.001 * static_cast<double>(k));
    EXPECT_EQ(row[c.ql + 1], l.q[1]);
    EXPECT_EQ(row[c.dqf], f.qd[0]);
    EXPECT_EQ(row[c.tauf + 1], f.tau[1]);
    EXPECT_EQ(row[c.fe_meas], f.force[0]);
    EXPECT_TRUE(std::isnan(row[c.xil])) << "the controllers' states are not on the wire";
    if (k >= 3) {
      EXPECT_EQ(row[c.ql_rx], state(0, k - 3, 0).q[0]) << k;
      EXPECT_EQ(row[c.qf_rx + 1], state(1, k - 3, 0).q[1]) << k;
      // clock_sync: one way = receive (t_send - hold) - the echoed send time.
      EXPECT_DOUBLE_EQ(row[c.d_fwd], (3e6 - 3e5 + 1000) * 1e-9) << k;
      EXPECT_DOUBLE_EQ(row[c.d_bwd], (3e6 - 3e5 - 1000) * 1e-9) << k;
    } else {
      // Before the first sample: the remote's configured initial state, no delay yet.
      EXPECT_EQ(row[c.ql_rx], s.leader.q0[0]) << k;
      EXPECT_EQ(row[c.d_fwd], 0.0);
    }
  }
  EXPECT_TRUE(std::isfinite(m.metrics.final_energy_error));
  EXPECT_GE(m.metrics.max_contact_force, 0.0);
}

TEST(McapRunLogs, MissingTicksAreWarnedAboutAndLeftOut) {
  teleop::testing::TempDir dir;
  const std::string path = (dir.path() / "rec.mcap").string();
  Synthetic syn;
  syn.skip_leader = {10, 11};
  syn.skip_follower = {20};
  syn.write(path);
  const io::MergedLogs m =
      mcap::merge_recording(mcap::read_recording(path, 0), scenario(0.03));
  EXPECT_EQ(m.log.rows(), 31u - 3u);  // ticks 0..30 less 10, 11, 20
  std::string all;
  for (const auto& w : m.warnings) all += w + "\n";
  EXPECT_NE(all.find("lacks 2 of the leader's ticks"), std::string::npos) << all;
  EXPECT_NE(all.find("lacks 1 of the follower's ticks"), std::string::npos) << all;
  EXPECT_NE(all.find("energies leave out their power"), std::string::npos) << all;
  // Follower ticks 13, 14 echo the missing leader samples 10, 11: NaN there.
  EXPECT_NE(all.find("2 of the follower's ticks (the first: 13) echo a leader sample"),
            std::string::npos)
      << all;
  EXPECT_NE(all.find("beyond the 31 ticks"), std::string::npos) << all;
}

TEST(McapRunLogs, BadRecordingsNameWhereTheyAreWrong) {
  teleop::testing::TempDir dir;
  const std::string path = (dir.path() / "rec.mcap").string();
  Synthetic syn;
  syn.close = false;  // what a killed recorder leaves
  syn.write(path);
  try {
    mcap::read_recording(path, -1);
    FAIL() << "a file without DataEnd and summary was accepted";
  } catch (const mcap::McapError& e) {
    const std::string w = e.what();
    EXPECT_EQ(w.rfind(path + ": offset ", 0), 0u) << w;
    EXPECT_NE(w.find("expected a DataEnd record"), std::string::npos) << w;
    EXPECT_NE(w.find("truncated"), std::string::npos) << w;
  }
  Synthetic{}.write(path);
  EXPECT_THROW(mcap::read_recording(path, 3), mcap::McapError);  // no pair 3
  // A message that is not a StateSample on a StateSample channel: named by channel and byte.
  {
    mcap::Writer w(path, {"ros2", "test"});
    const auto st = w.add_schema(runtime::kStateSampleType.name, "ros2msg", "x");
    const auto ch =
        w.add_channel(st, "/l", "cdr",
                      {{"dds_topic", "teleop/leader/state"}, {"dds_partition", "teleop-pair-0"}});
    const std::uint8_t bad[] = {0x00, 0x01, 0x00, 0x00, 1, 2};
    w.write_message(ch, 7, 1, 1, bad, sizeof bad);
    w.close();
  }
  try {
    mcap::read_recording(path, -1);
    FAIL() << "a short StateSample was accepted";
  } catch (const mcap::McapError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + ": channel /l message 7: byte 4: expected StateSample.pair");
  }
  // A recording of the layout before wire version 2: its role byte (0, the leader) where the
  // number is.
  {
    mcap::Writer w(path, {"ros2", "test"});
    const auto st = w.add_schema(runtime::kStateSampleType.name, "ros2msg", "x");
    const auto ch =
        w.add_channel(st, "/l", "cdr",
                      {{"dds_topic", "teleop/leader/state"}, {"dds_partition", "teleop-pair-0"}});
    std::uint8_t buf[runtime::kMaxCdrBytes];
    const std::size_t n = runtime::encode_cdr(state(0, 0, -1), buf, sizeof buf);
    buf[8] = 0;
    w.write_message(ch, 0, 1, 1, buf, n);
    w.close();
  }
  try {
    mcap::read_recording(path, -1);
    FAIL() << "a StateSample of another layout was accepted";
  } catch (const mcap::McapError& e) {
    EXPECT_EQ(std::string(e.what()), path +
                                         ": channel /l message 0: byte 8: expected "
                                         "StateSample.wire_version 2, found 0");
  }
  EXPECT_THROW(mcap::read_recording((dir.path() / "none.mcap").string(), -1), mcap::McapError);
}

}  // namespace
