// Instance floods (issue 22, part 2): a participant publishes state samples with ever new `pair`
// keys at a high rate into the real run's partition (tests/support/instance_flooder.cpp), on the topics
// the channel and the endpoints read. Each case asserts what the programs observably did: their
// resident memory while the flood lasts and after it stops (VmRSS from /proc), the loops'
// lateness, no safe-hold, and the dropped samples counted in <role>.json and channel.json.
// Found: the readers kept an instance per key (channel 29 → 182 MB, follower 45 → 194 MB in
// 10 s) and, when the flooder left, the receive threads stalled both loops by up to 270 ms
// (both safe-hold).

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "runtime_test_support.hpp"
#include "security_support.hpp"
#include "teleop/io/run_logs.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace {

using nlohmann::json;
using namespace teleop::testing;

const std::string kConst50 = R"({"type":"constant","value":0.05})";
const std::vector<std::string> kSets{"delay.forward=" + kConst50, "delay.backward=" + kConst50};
const std::vector<std::string> kRoles{"channel", "leader", "follower"};

// The pid of the process whose command line starts with `program` and contains "--domain"
// followed by `domain`; -1 if there is none.
int find_pid(const std::string& program, int domain) {
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline", std::ios::binary);
    std::vector<std::string> argv;
    for (std::string a; std::getline(in, a, '\0');) argv.push_back(a);
    if (argv.empty() || std::filesystem::path(argv[0]).filename() != program) continue;
    for (size_t i = 0; i + 1 < argv.size(); ++i)
      if (argv[i] == "--domain" && argv[i + 1] == std::to_string(domain)) return std::stoi(name);
  }
  return -1;
}

// VmRSS of a process in MB; -1 once it has gone.
double rss_mb(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1.0;
}

// Resident memory of the three programs: before the flood, and the most while and after it.
struct Memory {
  std::map<std::string, double> before, peak;
};

class Flood : public RuntimeTest, public ::testing::WithParamInterface<const char*> {
 protected:
  std::string vendor() const { return GetParam(); }
  // The three programs on vendor() for `duration` s; the flooder (its extra arguments) from
  // run time 1 s for `flood_s` s; the programs' memory sampled every 20 ms until they exit.
  // Fast DDS discovery and the DDS Security handshakes (extra with --security) take longer.
  Memory run_flooded(double duration, double flood_s, const std::vector<std::string>& flooder,
                     const std::vector<std::string>& extra = {}) {
    const bool slow = vendor() == "fastdds" || !extra.empty();
    start_at = realtime_now_ns() + (slow ? 3'000'000'000 : 1'500'000'000);
    std::vector<std::string> args{"--transport", vendor()};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<Process> p;
    for (const std::string& r : kRoles)
      p.push_back(start("teleop-" + r, out, duration, kSets, args));
    std::map<std::string, int> pid;
    Memory m;
    const auto run_time = [&] { return static_cast<double>(realtime_now_ns() - start_at) * 1e-9; };
    while (run_time() < 0.8) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (const std::string& r : kRoles) {
      pid[r] = find_pid("teleop-" + r, domain);
      m.before[r] = m.peak[r] = rss_mb(pid[r]);
    }
    // The flooder on Cyclone DDS against either vendor: a Fast DDS writer of this project
    // keeps 16 instances and refuses the 17th key. SCHED_FIFO below the loops, so that it
    // reaches its rate on this shared machine (an attacker elsewhere has a CPU of its own).
    std::vector<std::string> fa{std::string(TELEOP_TEST_BIN_DIR) + "/instance_flooder",
                                "--domain",
                                std::to_string(domain),
                                "--transport",
                                "cyclonedds",
                                "--rt-priority",
                                "50",
                                "--duration",
                                std::to_string(flood_s)};
    fa.insert(fa.end(), flooder.begin(), flooder.end());
    while (run_time() < 1.0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    Process fl(fa, out + "/instance_flooder.log");
    for (bool any = true; any;) {
      any = false;
      for (const std::string& r : kRoles) {
        const double mb = rss_mb(pid[r]);
        if (mb > 0) any = true;
        m.peak[r] = std::max(m.peak[r], mb);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    EXPECT_EQ(fl.wait(10), 0) << fl.log();
    flooded = sent_of(fl.log());
    EXPECT_GT(flooded, 0) << fl.log();
    for (size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p[i].wait(20), 0) << kRoles[i] << p[i].log();
    return m;
  }
  static long sent_of(const std::string& log) {
    const size_t at = log.find("sent ");
    return at == std::string::npos ? 0 : std::stol(log.substr(at + 5));
  }
  // What must hold after every flood: bounded memory, no safe-hold, the loops on time.
  void expect_unharmed(const Memory& m) {
    for (const std::string& r : kRoles) {
      SCOPED_TRACE(r);
      EXPECT_GT(m.before.at(r), 0.0);
      EXPECT_LT(m.peak.at(r) - m.before.at(r), kMaxGrowthMb)
          << r << " grew from " << m.before.at(r) << " to " << m.peak.at(r) << " MB";
      std::printf("%s: VmRSS %.1f -> at most %.1f MB\n", r.c_str(), m.before.at(r), m.peak.at(r));
    }
    std::printf("flooder: sent %ld\n", flooded);
    const json c = read_json(out + "/channel.json");
    std::printf("channel: rejected_foreign_key %s, rejected_resource_limits %s\n",
                c["rejected_foreign_key"].dump().c_str(),
                c["rejected_resource_limits"].dump().c_str());
    for (const char* r : {"leader", "follower"}) {
      SCOPED_TRACE(r);
      const json j = read_json(out + "/" + r + ".json");
      EXPECT_EQ(j["safe_hold_entries"], 0);
      EXPECT_EQ(j["mode_at_end"], "engaged");
      std::printf("%s: period_jitter_us %s, rejected %s\n", r, j["period_jitter_us"].dump().c_str(),
                  j["rejected"].dump().c_str());
      EXPECT_LT(j["period_jitter_us"]["max"].get<double>(), kMaxLatenessUs);
      EXPECT_LT(j["period_jitter_us"]["p99"].get<double>(),
                vendor() == "fastdds" ? kMaxP99LatenessFastUs : kMaxP99LatenessUs);
    }
  }
  long flooded = 0;
  // The bounds (docs/transport.md, "Floods"): a clean 8 s run grows by under 1 MB, a flooded
  // one here by under 0.5 MB (once 13 MB, under a load of 20 from other builds: what Cyclone's
  // gc thread had not freed yet); a reader that kept every key grew by 20–90 MB in the 4 s of
  // this flood. The lateness: the largest well below the 200 ms watchdog (the stall found was
  // 270 ms), the p99 that of a clean run on this shared 2-vCPU machine with room to spare
  // (70–90 µs, Fast DDS up to 270 µs).
  static constexpr double kMaxGrowthMb = 15.0;
  static constexpr double kMaxLatenessUs = 100'000.0;
  static constexpr double kMaxP99LatenessUs = 1'000.0;
  static constexpr double kMaxP99LatenessFastUs = 5'000.0;
};

// A participant without any credentials floods all four state topics of pair 0 with 20 000
// new keys a second for 4 s; it leaves 3 s before the run ends.
TEST_P(Flood, NewKeysOnEveryStateTopicLeaveMemoryAndLoopsAlone) {
  if (vendor() == "fastdds" && !kHaveFastDds) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  const Memory m = run_flooded(8.0, 4.0, {"--rate", "20000"});
  expect_unharmed(m);
  // Every flooded sample that reached a program is counted as dropped for its key, none
  // reached the protocol or the channel's queues.
  const json l = read_json(out + "/leader.json"), f = read_json(out + "/follower.json");
  const json c = read_json(out + "/channel.json");
  const long per_topic = flooded / 4;
  EXPECT_GT(l["rejected"]["foreign_key"].get<long>(), per_topic / 2);
  EXPECT_GT(f["rejected"]["foreign_key"].get<long>(), per_topic / 2);
  EXPECT_GT(c["rejected_foreign_key"].get<long>(), per_topic);  // two topics
  EXPECT_EQ(l["rejected"]["pair"], 0);
  EXPECT_EQ(f["rejected"]["pair"], 0);
  EXPECT_EQ(c["ignored_other_pairs"], 0);
  EXPECT_LE(l["rejected"]["foreign_key"].get<long>(), per_topic + 1);
}

// With DDS Security: a participant with the leader-0 key (it may publish teleop/leader/state in
// pair 0's partition, so the channel accepts its writer) floods that topic with new keys.
// Found: the channel grew to 209 MB and stalled. Cyclone only: a Cyclone flooder cannot
// handshake with Fast DDS programs (docs/transport.md, "DDS Security across vendors"), and a
// Fast DDS writer of this project stops at 16 keys.
TEST_P(Flood, TheLeaderKeyFloodingItsOwnTopicIsBoundedTheSameWay) {
  if (vendor() == "fastdds") GTEST_SKIP() << "the flooder is on Cyclone DDS (see above)";
  const std::string pki = out + "/pki";
  teleop::security::init_pki(pki, {});
  const Memory m = run_flooded(8.0, 4.0,
                               {"--rate", "20000", "--topics", "teleop/leader/state", "--pki", pki,
                                "--identity", "leader-0"},
                               {"--security", pki});
  expect_unharmed(m);
  const json c = read_json(out + "/channel.json");
  EXPECT_GT(c["rejected_foreign_key"].get<long>(), flooded / 2);
  EXPECT_LE(c["rejected_foreign_key"].get<long>(), flooded);
  EXPECT_EQ(c["ignored_other_pairs"], 0);
  for (const char* r : {"leader", "follower"})
    EXPECT_EQ(read_json(out + "/" + r + ".json")["rejected"]["foreign_key"], 0) << r;
}

INSTANTIATE_TEST_SUITE_P(Vendors, Flood, kVendors, vendor_name);

// On the transport alone: a flooder that comes first and fills the reader with keys must
// neither grow it nor take the real pair's place (resource limits alone would let it: Fast
// DDS's 16 instances per reader were taken by the first 16 keys, and the real pair's samples
// were then rejected at the limit).
class FloodFirst : public ::testing::TestWithParam<const char*> {};

TEST_P(FloodFirst, TheRealPairIsStillDeliveredAndTheOthersCounted) {
  namespace tr = teleop::transport;
  const std::string vendor = GetParam();
  if (vendor == "fastdds" && !kHaveFastDds) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  const int domain = 20 + static_cast<int>(getpid() % 80);
  auto rx_bus = tr::make_bus(vendor, {domain, 8});
  // On Cyclone DDS: a Fast DDS writer of this project keeps 16 instances (refuses the 17th).
  auto flood_bus = tr::make_bus(tr::kCycloneDds, {domain, 8});
  auto real_bus = tr::make_bus(vendor, {domain, 8});
  const std::string part = tr::pair_partition(0);
  std::atomic<long> real{0}, other{0};
  auto reader = rx_bus->pair_state_reader(
      tr::kLeaderStateTopic, part, 0,
      [&](const tr::WireState& s) { (s.pair == 0 ? real : other).fetch_add(1); });
  auto flooder = flood_bus->state_writer(tr::kLeaderStateTopic, part);
  auto writer = real_bus->state_writer(tr::kLeaderStateTopic, part);
  const auto matched = [&] {
    return flooder->matched() > 0 && writer->matched() > 0 && reader->matched() >= 2;
  };
  for (int i = 0; i < 1000 && !matched(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(matched());
  tr::WireState s;
  s.n_joints = 2;
  constexpr int kKeys = 2000;
  for (int k = 0; k < kKeys; ++k) {
    s.pair = 100 + static_cast<std::uint32_t>(k);
    s.seq = k + 1;
    flooder->publish(s);
    if (k % 100 == 99) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  s.pair = 0;
  for (int k = 0; k < 100; ++k) {
    s.seq = k + 1;
    writer->publish(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  for (int i = 0; i < 200 && real.load() < 95; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_GE(real.load(), 95) << "the real pair was locked out";
  EXPECT_EQ(other.load(), 0) << "other keys reached the handler";
  EXPECT_GE(reader->foreign_keys(), static_cast<std::uint64_t>(kKeys * 9 / 10));
  EXPECT_LE(reader->foreign_keys(), static_cast<std::uint64_t>(kKeys));
  EXPECT_EQ(reader->over_limits(), 0u) << "the other keys never reached the limits";
}

INSTANTIATE_TEST_SUITE_P(Vendors, FloodFirst, kVendors, vendor_name);

// The counters reach the summary of a run (runtime.<role>.rejected, runtime.channel).
TEST(FloodCounters, ReachTheRunSummary) {
  TempDir tmp;
  const auto p = [&](const char* f) { return (tmp.path() / f).string(); };
  const json jitter = {{"p50", 20.0}, {"p99", 80.0}, {"p999", 300.0}, {"max", 900.0}};
  const json endpoint = {
      {"period_jitter_us", jitter},
      {"overruns", 0},
      {"rejected", {{"total", 0}, {"foreign_key", 19980}, {"resource_limits", 2}}},
      {"safe_hold_entries", 0},
      {"samples_received", 7990},
      {"lost", 0},
      {"duplicate_peer_episodes", 0},
      {"fault", "none"}};
  std::ofstream(p("leader.json")) << endpoint.dump();
  std::ofstream(p("follower.json")) << endpoint.dump();
  const json dir = {{"received", 1},
                    {"forwarded", 1},
                    {"dropped", 0},
                    {"duplicated", 0},
                    {"out_of_bounds", 0},
                    {"upstream_lost", 0},
                    {"release_error_us", {{"p50", 1.0}, {"p99", 2.0}, {"max", 3.0}}}};
  std::ofstream(p("channel.json")) << json{
      {"forward", dir},
      {"backward", dir},
      {"rejected_foreign_key", 39960},
      {"rejected_resource_limits", 0}}.dump();
  std::vector<std::string> warnings;
  const json rt = teleop::io::runtime_summary_json(p("leader.json"), p("follower.json"),
                                                   p("channel.json"), warnings);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  EXPECT_EQ(rt["follower"]["rejected"]["foreign_key"], 19980);
  EXPECT_EQ(rt["leader"]["rejected"]["resource_limits"], 2);
  EXPECT_EQ(rt["channel"]["rejected_foreign_key"], 39960);
  EXPECT_EQ(rt["channel"]["rejected_resource_limits"], 0);
}

}  // namespace
