// DDS Security against the real programs (issue 13, "Tests"; docs/security.md): a secure run
// equals `teleop sim`; a stranger without credentials matches nothing and reaches nobody; a
// valid identity with the leader's permissions can do only what the leader may; every bad
// credential exits 3 naming the file and the reason; and on the wire the leader's state is
// visible without security and never with it.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/if_packet.h>
#include <net/ethernet.h>
#include <net/if.h>
#include <netinet/ip.h>
#include <netinet/udp.h>
#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/sha.h>
#include <openssl/x509.h>
#include <sched.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <thread>

#include "runtime_test_support.hpp"
#include "security_support.hpp"
#include "teleop/security/pki.hpp"
#include "teleop/transport/dds_state_link.hpp"
#include "teleop/transport/device_link.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace {

using namespace teleop::testing;
namespace sec = teleop::security;
namespace tr = teleop::transport;

// A domain of its own (serial with every DDS test through the resource lock).
int own_domain() { return 160 + static_cast<int>(getpid() % 40); }

std::string quote(const std::string& s) { return shell_quote(s); }

// The vendors a test runs on (issue 12: DDS Security on Fast DDS too, with the same PKI). A
// case on Fast DDS is skipped in a build without it.
bool needs_missing_fastdds(const std::string& transports) {
  return !kHaveFastDds && transports.find(tr::kFastDds) != std::string::npos;
}
#define SKIP_WITHOUT_FASTDDS(t) \
  if (needs_missing_fastdds(t)) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS"

// --- 1. a secure run equals teleop sim ------------------------------------------------------

struct RunCase {
  const char* transport;  // teleop run --transport
  const char* name;
};
void PrintTo(const RunCase& c, std::ostream* os) { *os << c.transport; }
const std::vector<RunCase> kRunCases = {
    {"cyclonedds", "CycloneDds"},
    {"fastdds", "FastDds"},
};
std::string run_case_name(const ::testing::TestParamInfo<RunCase>& i) { return i.param.name; }

// The transport each program was given, as teleop run --transport names it.
std::string transport_of(const std::string& spec, const std::string& role) {
  if (spec.find('=') == std::string::npos) return spec;
  const std::size_t at = spec.find(role + "=");
  if (at == std::string::npos) return tr::kCycloneDds;
  const std::size_t from = at + role.size() + 1;
  return spec.substr(from, spec.find(',', from) - from);
}

class SecureRun : public ::testing::TestWithParam<RunCase> {};

TEST_P(SecureRun, PaperScenarioMatchesTeleopSimWithin3Percent) {
  const std::string transport = GetParam().transport;
  SKIP_WITHOUT_FASTDDS(transport);
  TempDir tmp;
  const std::string out = tmp.path().string();
  const auto sim = run_teleop("sim " + kPaper + " --duration 8 --quiet --out " + out + "/sim");
  ASSERT_EQ(sim.code, 0) << sim.output;
  const auto run = run_teleop("run " + kPaper + " --secure --duration 8 --domain " +
                              std::to_string(own_domain()) + " --transport " + transport +
                              " --out " + out + "/run");
  ASSERT_EQ(run.code, 0) << run.output;
  const std::string tag = "DDS Security (throw-away PKI in ";
  const std::size_t at = run.output.find(tag);
  ASSERT_NE(at, std::string::npos) << run.output;
  const std::size_t from = at + tag.size();
  const std::string pki = run.output.substr(from, run.output.find(')', from) - from);
  const json a = read_json(out + "/sim/summary.json")["controllers"]["afpd_d"];
  const json b = read_json(out + "/run/summary.json")["controllers"]["afpd_d"];
  for (const char* m : {"rms_tracking_error", "rms_delayed_tracking_error"}) {
    const double x = a[m].get<double>(), y = b[m].get<double>();
    EXPECT_NEAR(y, x, 0.03 * x) << m;
  }
  const json rt = read_json(out + "/run/summary.json")["runtime"];
  EXPECT_EQ(rt["leader"]["safe_hold_entries"], 0);
  EXPECT_EQ(rt["follower"]["safe_hold_entries"], 0);
  // Each program ran on the vendor it was given, and from the first tick.
  for (const char* role : {"leader", "channel", "follower"})
    EXPECT_EQ(rt["transport"][role], transport_of(transport, role)) << role;
  // ... and secured, each as its own identity (<role>.json "security", merged).
  for (const auto& [role, identity] : {std::pair<const char*, const char*>{"leader", "leader-0"},
                                       {"channel", "channel"},
                                       {"follower", "follower-0"}})
    EXPECT_EQ(rt["security"][role], json({{"identity", identity}})) << role << "\n" << rt.dump();
  for (const char* side : {"leader", "follower"})
    EXPECT_EQ(read_json(out + "/run/" + side + ".json")["first_tick"], 0) << side;
  // The throw-away PKI is gone with the run.
  EXPECT_FALSE(pki.empty());
  EXPECT_FALSE(std::filesystem::exists(pki)) << pki;
}

INSTANTIATE_TEST_SUITE_P(Vendors, SecureRun, ::testing::ValuesIn(kRunCases), run_case_name);

// --- 2. a stranger without credentials ------------------------------------------------------

struct StrangerResult {
  long matched_readers = -1, matched_writers = -1, received = -1, sent = -1;
};

StrangerResult parse_stranger(const std::string& text) {
  StrangerResult r;
  std::istringstream in(text);
  std::string k;
  long v = 0;
  while (in >> k >> v) {
    if (k == "matched_readers") r.matched_readers = v;
    if (k == "matched_writers") r.matched_writers = v;
    if (k == "received") r.received = v;
    if (k == "sent") r.sent = v;
  }
  return r;
}

// teleop run (plain or --secure) on `transport` with the stranger, on the same vendor,
// publishing on every topic for 3 s of it.
StrangerResult run_with_stranger(const std::string& transport, const std::string& out, bool secure,
                                 CommandResult& run) {
  const int domain = own_domain();
  std::vector<std::string> argv{
      kBin + "/teleop",       "run",     kPaper,  "--duration", "6",           "--domain",
      std::to_string(domain), "--quiet", "--out", out,          "--transport", transport};
  if (secure) argv.push_back("--secure");
  std::filesystem::create_directories(out);
  Process p(argv, out + "/teleop-run.log");
  // Into the run (t0 at 2 s after launch, 3 s with a Fast DDS program).
  std::this_thread::sleep_for(std::chrono::milliseconds(transport == tr::kFastDds ? 3500 : 2500));
  const CommandResult s = run_command(quote(std::string(TELEOP_TEST_BIN_DIR) + "/sample_injector") +
                                      " --domain " + std::to_string(domain) +
                                      " --kind stranger --count 3000 --transport " + transport);
  run.code = p.wait(60);
  run.output = p.log();
  EXPECT_EQ(s.code, 0) << s.output;
  return parse_stranger(s.output);
}

class Stranger : public ::testing::TestWithParam<const char*> {};

TEST_P(Stranger, WithoutCredentialsMatchesNothingAndReachesNobody) {
  const std::string transport = GetParam();
  SKIP_WITHOUT_FASTDDS(transport);
  TempDir tmp;
  // Control: without security the stranger sees the run and disturbs it (so this test can
  // tell the two apart).
  CommandResult plain;
  const StrangerResult p =
      run_with_stranger(transport, tmp.path().string() + "/plain", false, plain);
  EXPECT_GT(p.matched_readers, 0);
  EXPECT_GT(p.matched_writers, 0);
  EXPECT_GT(p.received, 1000);
  // Secure: nothing matches, nothing arrives either way, the run is undisturbed.
  CommandResult secure;
  const std::string dir = tmp.path().string() + "/secure";
  const StrangerResult s = run_with_stranger(transport, dir, true, secure);
  ASSERT_EQ(secure.code, 0) << secure.output;
  EXPECT_GT(s.sent, 10000);
  EXPECT_EQ(s.matched_readers, 0);
  EXPECT_EQ(s.matched_writers, 0);
  EXPECT_EQ(s.received, 0);
  const json rt = read_json(dir + "/summary.json")["runtime"];
  for (const char* side : {"leader", "follower"}) {
    EXPECT_EQ(rt[side]["rejected"]["total"], 0) << side;
    EXPECT_EQ(rt[side]["safe_hold_entries"], 0) << side;
    EXPECT_EQ(rt[side]["fault"], "none") << side;
    EXPECT_EQ(rt["transport"][side], transport) << side;
  }
  // Every sample the endpoints received is one the channel forwarded, and the channel
  // received exactly what the two endpoints sent (no stranger sample in its input).
  const json ch = read_json(dir + "/channel.json");
  const json lj = read_json(dir + "/leader.json"), fj = read_json(dir + "/follower.json");
  EXPECT_LE(fj["samples_received"].get<double>(), ch["forward"]["forwarded"].get<double>());
  EXPECT_LE(lj["samples_received"].get<double>(), ch["backward"]["forwarded"].get<double>());
  // A stranger sample among the real ones would break the sequence (its seq counts from 1):
  // thousands lost. A few best-effort samples lost on a loaded machine are not its doing (seen
  // on Fast DDS, plain runs as well: 15 of 4000 with a load average of 8 on two cores).
  for (const char* d : {"forward", "backward"})
    EXPECT_LE(ch[d]["upstream_lost"].get<double>(), 0.02 * ch[d]["received"].get<double>()) << d;
  EXPECT_EQ(ch["forward"]["out_of_bounds"], 0);
}

INSTANTIATE_TEST_SUITE_P(Vendors, Stranger, kVendors, vendor_name);

// --- 3. valid identities that may not do what they try ---------------------------------------

tr::DdsSecurityFiles files_of(const std::string& dir, const std::string& id) {
  const sec::IdentityFiles f = sec::identity_files(dir, id);
  return {f.identity_ca,    f.identity_certificate, f.private_key,
          f.permissions_ca, f.governance,           f.permissions};
}

class LocalAccess : public ::testing::TestWithParam<const char*> {};

TEST_P(LocalAccess, LeaderPermissionsCannotWriteFollowerTopicsNorReadAnotherPair) {
  const std::string transport = GetParam();
  SKIP_WITHOUT_FASTDDS(transport);
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::PkiOptions o;
  o.pairs = 2;
  sec::init_pki(dir, o);
  tr::BusOptions bo(own_domain(), 8);
  bo.security = files_of(dir, "leader-0");
  auto bus = tr::make_bus(transport, bo);
  const std::string p0 = tr::pair_partition(0), p1 = tr::pair_partition(1);
  // What the leader may do works (the identity is valid and the refusals below are not a
  // participant that can do nothing).
  EXPECT_NO_THROW(bus->state_writer(tr::kLeaderStateTopic, p0));
  EXPECT_NO_THROW(bus->state_reader(tr::kFollowerDelayedTopic, p0, [](const tr::WireState&) {}));
  EXPECT_NO_THROW(bus->status_writer());
  // The follower's topics: neither its state nor the delayed leader state it obeys.
  for (const char* t :
       {tr::kFollowerStateTopic, tr::kLeaderDelayedTopic, tr::kFollowerDelayedTopic}) {
    try {
      bus->state_writer(t, p0);
      ADD_FAILURE() << "leader-0 could write " << t;
    } catch (const tr::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find("Not Allowed By Security"), std::string::npos)
          << e.what();
    }
  }
  // Another pair: not even its own topics.
  EXPECT_THROW(bus->state_reader(tr::kFollowerDelayedTopic, p1, [](const tr::WireState&) {}),
               tr::DdsError);
  EXPECT_THROW(bus->state_writer(tr::kLeaderStateTopic, p1), tr::DdsError);
  EXPECT_THROW(bus->state_reader(tr::kLeaderStateTopic, p0, [](const tr::WireState&) {}),
               tr::DdsError);
  EXPECT_THROW(bus->stats_writer(), tr::DdsError);
}

INSTANTIATE_TEST_SUITE_P(Vendors, LocalAccess, kVendors, vendor_name);

// --- 3a. a device identity is its namespace's only (docs/security.md, "Permissions") --------

// measured_js of the follower in namespace ns, with the credentials `writer` (device-follower-0
// of some grant) writing and the genuine follower-0 reading: each in a child process.
struct BoundaryHeard {
  bool refused = false;  // the writer's participant refused to create the writer (DdsError)
  int writer_matched = -1, reader_matched = -1, reader_got = -1;
};

void child_to(const std::filesystem::path& err) {
  const int fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd >= 0) dup2(fd, 2);
}

BoundaryHeard follower_hears_device(const std::string& transport, const std::string& ns,
                                    const tr::DdsSecurityFiles& reader_files,
                                    const tr::DdsSecurityFiles& writer_files,
                                    const std::filesystem::path& tmp) {
  const int domain = own_domain();
  const std::string topic =
      tr::ros_to_dds_topic(tr::device_topic(ns, 0, "follower", tr::kMeasuredJs));
  const std::vector<std::string> names{"joint1", "joint2"};
  std::fflush(stdout);
  const pid_t reader = fork();
  if (reader == 0) {
    child_to(tmp / "reader.err");
    int matched = 0, got_n = -1;
    try {
      tr::BusOptions bo(domain, 8);
      bo.security = reader_files;
      auto bus = tr::make_bus(transport, bo);
      std::atomic<int> got{0};
      auto r = tr::device_bus(*bus).joints_reader(topic, names, tr::DeviceQos::kSensorData,
                                                  [&](const tr::DeviceJoints&) { ++got; });
      for (int i = 0; i < 500; ++i) {
        matched = std::max(matched, r->matched());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      got_n = got.load();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "reader: %s\n", e.what());
    }
    std::ofstream(tmp / "reader.txt") << matched << " " << got_n << "\n";
    _exit(0);
  }
  const pid_t writer = fork();
  if (writer == 0) {
    child_to(tmp / "writer.err");
    int matched = -1, refused = 0;
    try {
      tr::BusOptions bo(domain, 8);
      bo.security = writer_files;
      auto bus = tr::make_bus(transport, bo);
      std::unique_ptr<tr::JointsWriter> w;
      try {
        w = tr::device_bus(*bus).joints_writer(topic, names, tr::DeviceQos::kSensorData);
      } catch (const tr::DdsError& e) {
        // Cyclone: "Not Allowed By Security"; Fast DDS's boundary bus: "cannot create the
        // writer" (its security plugin logs the rule). The controls tell it is the grant.
        refused = 1;
        std::fprintf(stderr, "writer: %s\n", e.what());
      }
      tr::DeviceJoints s;
      s.n_position = s.n_velocity = s.n_effort = 2;
      matched = 0;
      for (int i = 0; w && i < 400; ++i) {
        s.stamp_ns = i;
        w->publish(s);
        matched = std::max(matched, w->matched());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "writer: %s\n", e.what());
    }
    std::ofstream(tmp / "writer.txt") << refused << " " << matched << "\n";
    _exit(0);
  }
  int st = 0;
  EXPECT_EQ(waitpid(writer, &st, 0), writer);
  EXPECT_EQ(waitpid(reader, &st, 0), reader);
  BoundaryHeard h;
  int refused = 0;
  std::istringstream(slurp(tmp / "writer.txt")) >> refused >> h.writer_matched;
  std::istringstream(slurp(tmp / "reader.txt")) >> h.reader_matched >> h.reader_got;
  h.refused = refused != 0;
  std::printf("%s on %s: writer refused %d, matched %d; follower matched %d, received %d\n",
              transport.c_str(), topic.c_str(), refused, h.writer_matched, h.reader_matched,
              h.reader_got);
  return h;
}

class DeviceNamespaceAccess : public ::testing::TestWithParam<const char*> {};

// One PKI issued for namespace /site_b (the endpoints' and devices' grants name its topics),
// and in it (same CAs) a second device-follower-0 granted /site_a's topics only. On /site_b's
// measured_js the genuine follower-0 hears the /site_b device (the control); the /site_a
// device's participant refuses it the writer, and the follower matches nothing and receives
// nothing from it.
TEST_P(DeviceNamespaceAccess, DeviceIdentityOfNamespaceAIsRefusedOnNamespaceBsTopics) {
  const std::string transport = GetParam();
  SKIP_WITHOUT_FASTDDS(transport);
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string(), a = (tmp.path() / "a").string();
  sec::PkiOptions o;
  o.device_namespace = "/site_b";
  sec::init_pki(dir, o);
  EXPECT_EQ(sec::pki_device_namespace(dir), "/site_b");
  // /site_a's device: the same CAs (dir/ca), its files in a directory of their own.
  std::filesystem::create_directories(a);
  std::filesystem::permissions(a, std::filesystem::perms::owner_all);
  for (const char* f : {"identity_ca.pem", "permissions_ca.pem", "governance.p7s"})
    std::filesystem::copy_file(std::filesystem::path(dir) / f, std::filesystem::path(a) / f);
  std::filesystem::create_directory_symlink(std::filesystem::path(dir) / "ca",
                                            std::filesystem::path(a) / "ca");
  const auto now = static_cast<std::int64_t>(std::time(nullptr));
  sec::issue_identity(a, "device-follower-0", sec::device_access("follower", 0, "/site_a"),
                      now - 60, now + 3600);
  const tr::DdsSecurityFiles follower = files_of(dir, "follower-0");
  const BoundaryHeard real = follower_hears_device(transport, "/site_b", follower,
                                                   files_of(dir, "device-follower-0"), tmp.path());
  EXPECT_FALSE(real.refused);
  EXPECT_GT(real.writer_matched, 0);
  EXPECT_GT(real.reader_got, 0);
  const BoundaryHeard other = follower_hears_device(transport, "/site_b", follower,
                                                    files_of(a, "device-follower-0"), tmp.path());
  EXPECT_TRUE(other.refused);
  EXPECT_EQ(other.reader_matched, 0);
  EXPECT_EQ(other.reader_got, 0);
  // Its own namespace it may write (the identity is valid, the refusal is the grant's).
  tr::BusOptions bo(own_domain(), 8);
  bo.security = files_of(a, "device-follower-0");
  auto bus = tr::make_bus(transport, bo);
  EXPECT_NO_THROW(tr::device_bus(*bus).joints_writer(
      tr::ros_to_dds_topic(tr::device_topic("/site_a", 0, "follower", tr::kMeasuredJs)),
      {"joint1", "joint2"}, tr::DeviceQos::kSensorData));
}

INSTANTIATE_TEST_SUITE_P(Vendors, DeviceNamespaceAccess, kVendors, vendor_name);

// A writer of the delayed leader state (which the follower obeys) with some credentials, and the
// genuine follower-0 reading it: each in a child process of its own (Cyclone's security plugins
// are per domain and process; Fast DDS's threads must not be forked), the test process itself
// never touching DDS.
struct Heard {
  int writer_matched = -1, follower_matched = -1, follower_got = -1;
};

struct PeerCase {
  const char* writer;    // the transport of the participant under test
  const char* follower;  // the transport of the genuine follower
  const char* name;
};
void PrintTo(const PeerCase& c, std::ostream* os) { *os << c.name; }

Heard follower_hears(const PeerCase& c, const tr::DdsSecurityFiles& follower_files,
                     const tr::DdsSecurityFiles& writer_files, const std::filesystem::path& tmp) {
  const int domain = own_domain();
  const std::string follower_out = (tmp / "follower.txt").string();
  const std::string writer_out = (tmp / "writer.txt").string();
  std::filesystem::remove(follower_out);
  std::filesystem::remove(writer_out);
  std::fflush(stdout);  // or the children would print what the parent had not yet
  const pid_t follower = fork();
  if (follower == 0) {
    // What the vendor's plugins say (SecureCrossVendor.* reads it).
    const int err = open((tmp / "follower.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err >= 0) dup2(err, 2);
    int matched = 0, got_n = -1;
    try {
      tr::BusOptions good(domain, 8);
      good.security = follower_files;
      auto bus = tr::make_bus(c.follower, good);
      std::atomic<int> got{0};
      auto reader = bus->state_reader(tr::kLeaderDelayedTopic, tr::pair_partition(0),
                                      [&](const tr::WireState&) { got.fetch_add(1); });
      for (int i = 0; i < 600; ++i) {
        matched = std::max(matched, reader->matched());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      got_n = got.load();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "follower: %s\n", e.what());
    }
    std::ofstream(follower_out) << matched << " " << got_n << "\n";
    _exit(0);
  }
  const pid_t writer = fork();
  if (writer == 0) {
    const int err = open((tmp / "writer.err").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err >= 0) dup2(err, 2);
    int matched = -1;
    try {
      tr::BusOptions bo(domain, 8);
      bo.security = writer_files;
      auto bus = tr::make_bus(c.writer, bo);
      auto w = bus->state_writer(tr::kLeaderDelayedTopic, tr::pair_partition(0));
      tr::WireState s;
      s.n_joints = 2;
      matched = 0;
      for (int i = 0; i < 500; ++i) {
        s.seq = i;
        w->publish(s);
        matched = std::max(matched, w->matched());
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "writer: %s\n", e.what());
    }
    std::ofstream(writer_out) << matched << "\n";
    _exit(0);
  }
  int st = 0;
  EXPECT_EQ(waitpid(writer, &st, 0), writer);
  EXPECT_EQ(waitpid(follower, &st, 0), follower);
  Heard h;
  std::istringstream(slurp(writer_out)) >> h.writer_matched;
  std::istringstream(slurp(follower_out)) >> h.follower_matched >> h.follower_got;
  std::printf("%s: writer matched %d, follower matched %d, received %d\n", c.name, h.writer_matched,
              h.follower_matched, h.follower_got);
  return h;
}

class PeerAccess : public ::testing::TestWithParam<PeerCase> {
 protected:
  void SetUp() override {
    SKIP_WITHOUT_FASTDDS(std::string(GetParam().writer) + GetParam().follower);
    sec::init_pki(dir, {});
    sec::init_pki(rogue, {});
  }
  // The genuine channel is heard by follower-0 (the control); the participant with the files
  // of `rogue_id` in the rogue directory creates its writer, and nobody matches it.
  void expect_only_the_genuine_heard(const std::string& rogue_id) {
    const tr::DdsSecurityFiles follower = files_of(dir, "follower-0");
    const Heard real = follower_hears(GetParam(), follower, files_of(dir, "channel"), tmp.path());
    EXPECT_GT(real.writer_matched, 0);
    EXPECT_GT(real.follower_got, 0);
    const Heard r = follower_hears(GetParam(), follower, files_of(rogue, rogue_id), tmp.path());
    EXPECT_EQ(r.writer_matched, 0);
    EXPECT_EQ(r.follower_matched, 0);
    EXPECT_EQ(r.follower_got, 0);
  }
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string(), rogue = (tmp.path() / "rogue").string();
};

// A participant that signs itself a grant for everything with its own permissions CA has a
// valid identity, but the others do not accept its permissions: it matches nothing.
TEST_P(PeerAccess, SelfSignedPermissionsAreRefusedByThePeers) {
  // leader-0's real identity, with rogue permissions: every topic of pair 0 both ways.
  std::vector<sec::TopicAccess> all;
  for (const char* t : {tr::kLeaderStateTopic, tr::kFollowerStateTopic, tr::kLeaderDelayedTopic,
                        tr::kFollowerDelayedTopic})
    for (const sec::Access a : {sec::Access::kPublish, sec::Access::kSubscribe})
      all.push_back({a, t, tr::pair_partition(0)});
  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  const std::string xml = sec::permissions_xml("leader-0", all, now - 60, now + 3600, 0, 230);
  namespace fs = std::filesystem;
  const fs::path r(rogue);
  spit(r / "leader-0.permissions.p7s",
       sec::smime_sign(xml, (r / "permissions_ca.pem").string(),
                       (r / "ca" / "permissions_ca.key.pem").string()));
  for (const char* f : {"leader-0.cert.pem", "leader-0.key.pem", "identity_ca.pem"})
    fs::copy_file(fs::path(dir) / f, r / f, fs::copy_options::overwrite_existing);
  // The rogue's governance is its own CA's too (it must verify with the CA it names).
  expect_only_the_genuine_heard("leader-0");
}

// An identity certificate issued by another identity CA (a forged "channel": the real subject
// name, with permissions its CA signed as well): the participant is created with its own CA,
// and the peers, who trust only theirs, refuse it in the handshake.
TEST_P(PeerAccess, IdentityFromAnotherCaIsRefusedByThePeers) {
  expect_only_the_genuine_heard("channel");
}

INSTANTIATE_TEST_SUITE_P(Vendors, PeerAccess,
                         ::testing::Values(PeerCase{"cyclonedds", "cyclonedds", "CycloneDds"},
                                           PeerCase{"fastdds", "fastdds", "FastDds"},
                                           // A Cyclone participant under test and a Fast DDS
                                           // follower: Cyclone starts these handshakes (below).
                                           PeerCase{"cyclonedds", "fastdds", "CycloneToFastDds"}),
                         [](const auto& i) { return std::string(i.param.name); });

// --- 3b. across vendors (issue 12) ------------------------------------------------------------
//
// The participant with the lower GUID starts the handshake (DDS Security 1.1, 9.3.2; both
// vendors), and with credentials the GUID's first 47 bits are the SHA-256 of the certificate's
// subject name. Fast DDS 2.9.1 starts a handshake with DH+MODP-2048-256 and its public key as
// raw big-endian bytes (PKIDH.cpp, store_dh_public_key: BN_bn2bin), which Cyclone 0.10 reads
// as an ASN.1 INTEGER and refuses; a handshake Cyclone starts it answers with Cyclone's choice
// (ECDH, for EC keys) and that works. So across vendors a pair of participants authenticates
// only if the Cyclone one has the lower GUID: "CN=channel,O=teleop" hashes below
// "CN=follower-0,O=teleop", so the channel starts their handshake.

// The first 6 bytes of the GUID prefix of a participant with this certificate, as both vendors
// derive it (0x80 | the first 47 bits of SHA-256 over the DER subject name).
std::string adjusted_guid_prefix(const std::string& cert_pem) {
  std::unique_ptr<BIO, decltype(&BIO_free)> bio(
      BIO_new_mem_buf(cert_pem.data(), static_cast<int>(cert_pem.size())), &BIO_free);
  std::unique_ptr<X509, decltype(&X509_free)> cert(
      PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr), &X509_free);
  if (!cert) return {};
  unsigned char md[SHA256_DIGEST_LENGTH];
  unsigned int n = 0;
  if (X509_NAME_digest(X509_get_subject_name(cert.get()), EVP_sha256(), md, &n) != 1) return {};
  char hex[13];
  unsigned char p[6];
  p[0] = static_cast<unsigned char>(0x80 | (md[0] >> 1));
  for (int i = 1; i < 6; ++i) p[i] = static_cast<unsigned char>((md[i - 1] << 7) | (md[i] >> 1));
  for (int i = 0; i < 6; ++i) std::snprintf(hex + 2 * i, 3, "%02x", p[i]);
  return hex;
}

class SecureCrossVendor : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!kHaveFastDds) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
    sec::init_pki(dir, {});
    // The precondition of both tests: the channel starts its handshake with follower-0.
    const std::string ch =
        adjusted_guid_prefix(slurp(std::filesystem::path(dir) / "channel.cert.pem"));
    const std::string fo =
        adjusted_guid_prefix(slurp(std::filesystem::path(dir) / "follower-0.cert.pem"));
    ASSERT_FALSE(ch.empty());
    ASSERT_LT(ch, fo) << "channel " << ch << ", follower-0 " << fo;
  }
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
};

TEST_F(SecureCrossVendor, SecureHandshakeWorksWhenCycloneStartsIt) {
  const Heard h = follower_hears({"cyclonedds", "fastdds", "CycloneChannelFastDdsFollower"},
                                 files_of(dir, "follower-0"), files_of(dir, "channel"), tmp.path());
  EXPECT_GT(h.writer_matched, 0);
  EXPECT_GT(h.follower_matched, 0);
  EXPECT_GT(h.follower_got, 100);  // of 500, one every 10 ms, after discovery and handshake
}

TEST_F(SecureCrossVendor, SecureHandshakeFailsWhenFastDdsStartsIt) {
  const PeerCase c{"fastdds", "cyclonedds", "FastDdsChannelCycloneFollower"};
  // Control: the same two without DDS Security hear each other.
  const Heard plain = follower_hears(c, {}, {}, tmp.path());
  EXPECT_GT(plain.follower_got, 100);
  // With it: nothing matches, nothing arrives, and Cyclone says why.
  const Heard h =
      follower_hears(c, files_of(dir, "follower-0"), files_of(dir, "channel"), tmp.path());
  EXPECT_EQ(h.writer_matched, 0);
  EXPECT_EQ(h.follower_matched, 0);
  EXPECT_EQ(h.follower_got, 0);
  const std::string err = slurp(tmp.path() / "follower.err");
  EXPECT_NE(err.find("Begin handshake reply failed: Failed to convert octet sequence to ASN1 "
                     "integer"),
            std::string::npos)
      << err;
}

// teleop run refuses DDS Security with the vendors mixed, before it starts anything.
TEST(SecureRunMixedVendors, AreRefusedWithExit2AndTheReason) {
  if (!kHaveFastDds) GTEST_SKIP() << "built without TELEOP_WITH_FASTDDS";
  TempDir tmp;
  for (const char* mix : {"leader=fastdds,channel=cyclonedds,follower=fastdds",
                          "leader=cyclonedds,channel=fastdds,follower=cyclonedds"}) {
    const auto run = run_teleop("run " + kPaper + " --secure --duration 2 --domain " +
                                std::to_string(own_domain()) + " --transport " + mix + " --out " +
                                tmp.path().string() + "/run");
    EXPECT_EQ(run.code, 2) << run.output;
    EXPECT_NE(run.output.find("DDS Security needs the three programs on one vendor"),
              std::string::npos)
        << run.output;
    EXPECT_NE(run.output.find("Failed to convert octet sequence to ASN1 integer"),
              std::string::npos)
        << run.output;
    EXPECT_FALSE(std::filesystem::exists(tmp.path() / "run" / "leader.log")) << mix;
  }
}

// --- 4. bad credentials: exit 3, the file and the reason -----------------------------------

class BadCredentials : public ::testing::TestWithParam<BadCredential> {};

int run_leader(const std::string& pki, const std::string& out, std::string& log,
               const std::string& transport = tr::kCycloneDds) {
  std::filesystem::create_directories(out);
  Process p({kBin + "/teleop-leader", "--config", kPaper, "--domain", std::to_string(own_domain()),
             "--security", pki, "--match-timeout", "1", "--duration", "1", "--out", out,
             "--rt-priority", "0", "--quiet", "--transport", transport},
            out + "/leader.log");
  const int rc = p.wait(30);
  log = p.log();
  return rc;
}

TEST_P(BadCredentials, ExitWith3NamingTheFileAndTheReason) {
  const BadCredential& c = GetParam();
  TempDir tmp;
  const std::string pki = (tmp.path() / "pki").string();
  make_bad_pki(pki, (tmp.path() / "other").string(), c.name);
  std::string log;
  EXPECT_EQ(run_leader(pki, (tmp.path() / "out").string(), log), 3) << log;
  EXPECT_NE(log.find("teleop-leader: DDS Security: " + pki + "/" + c.file + ": "),
            std::string::npos)
      << log;
  EXPECT_NE(log.find(c.reason), std::string::npos) << log;
}

INSTANTIATE_TEST_SUITE_P(Cases, BadCredentials, ::testing::ValuesIn(bad_credentials()),
                         [](const auto& info) { return std::string(info.param.name); });

// The control: good credentials get past the checks and the participant is created (by either
// vendor's plugins); with no peer the leader then exits 3 for the match timeout, and says that
// instead.
class BadCredentialsControl : public ::testing::TestWithParam<const char*> {};

TEST_P(BadCredentialsControl, GoodCredentialsGetToTheMatchTimeout) {
  const std::string transport = GetParam();
  SKIP_WITHOUT_FASTDDS(transport);
  TempDir tmp;
  const std::string pki = (tmp.path() / "pki").string();
  sec::init_pki(pki, {});
  std::string log;
  EXPECT_EQ(run_leader(pki, (tmp.path() / "out").string(), log, transport), 3) << log;
  EXPECT_EQ(log.find("DDS Security:"), std::string::npos) << log;
  EXPECT_NE(log.find("teleop/leader/state"), std::string::npos) << log;
  EXPECT_NE(log.find("transport " + transport), std::string::npos) << log;
}

INSTANTIATE_TEST_SUITE_P(Vendors, BadCredentialsControl, kVendors, vendor_name);

// --- 4b. credentials that expire during a run (issue 22) -------------------------------------
// A PKI valid 12 s from now and a 20 s run: every program warns at start, naming its file.
// Cyclone DDS 0.10 ends the matches at the expiry: both endpoints lose their peer and report
// credentials_expired (status, <role>.json, summary) and teleop run fails; without the fault they
// sat in safe-hold to the end, fault none, exit 0. Fast DDS 2.9 checks the validity only in
// the handshake: the samples keep flowing to the end and there is no fault to report.

class ExpiryDuringRun : public ::testing::TestWithParam<const char*> {};

TEST_P(ExpiryDuringRun, CycloneEndsTheMatchesAndTheEndpointsReportItFastDdsKeepsThem) {
  const std::string transport = GetParam();
  SKIP_WITHOUT_FASTDDS(transport);
  TempDir tmp;
  const std::string pki = (tmp.path() / "pki").string(), out = (tmp.path() / "run").string();
  sec::PkiOptions po;
  po.now_s = static_cast<std::int64_t>(std::time(nullptr));
  po.valid_seconds = 12;
  sec::init_pki(pki, po);
  const auto run =
      run_teleop("run " + kPaper + " --security " + pki + " --duration 20 --domain " +
                 std::to_string(own_domain()) + " --transport " + transport + " --out " + out);
  const json summary = read_json(out + "/summary.json")["runtime"];
  const json leader = read_json(out + "/leader.json");
  const double expired_at =
      static_cast<double>(po.now_s + po.valid_seconds) - leader["start_at_ns"].get<double>() * 1e-9;
  ASSERT_GT(expired_at, 2.0) << "the run started too late to see the expiry\n" << run.output;
  ASSERT_LT(expired_at, 17.0) << run.output;
  for (const auto& [side, id] : {std::pair<std::string, std::string>{"leader", "leader-0"},
                                 {"follower", "follower-0"},
                                 {"channel", "channel"}}) {
    const std::string log = read_file(out + "/" + side + ".log");
    EXPECT_NE(log.find("DDS Security: warning: " + pki + "/" + id + ".cert.pem: expires at "),
              std::string::npos)
        << log;
    EXPECT_NE(log.find("before the end of the run"), std::string::npos) << log;
  }
  const bool cyclone = transport == tr::kCycloneDds;
  for (const std::string side : {"leader", "follower"}) {
    const json j = read_json(out + "/" + side + ".json");
    const Csv c = read_csv(out + "/" + side + ".csv");
    ASSERT_FALSE(c.rows.empty()) << side;
    // The newest sample of the remote side it accepted, in the remote's run time.
    const double last_heard = c.at(c.rows.size() - 1, "rx_seq") * 1e-3;
    if (cyclone) {
      EXPECT_EQ(j["fault"], "credentials_expired") << side << "\n" << run.output;
      EXPECT_EQ(summary[side]["fault"], "credentials_expired") << side;
      EXPECT_EQ(j["mode_at_end"], "safe-hold") << side;
      EXPECT_LT(last_heard, expired_at + 0.05) << side << ": heard after the expiry";
      EXPECT_NE(read_file(out + "/" + side + ".log")
                    .find("was lost when the DDS Security credentials expired (" + pki + "/"),
                std::string::npos)
          << side;
    } else {
      EXPECT_EQ(j["fault"], "none") << side << "\n" << run.output;
      EXPECT_GT(last_heard, expired_at + 3.0) << side << ": the samples stopped at the expiry";
    }
  }
  if (cyclone)
    EXPECT_NE(run.code, 0) << run.output;
  else
    EXPECT_EQ(run.code, 0) << run.output;
}

INSTANTIATE_TEST_SUITE_P(Vendors, ExpiryDuringRun, kVendors, vendor_name);

// --- 5. on the wire ----------------------------------------------------------------------------

// Every UDP payload on `lo` of this network namespace, searched for 8 bytes.
class Capture {
 public:
  explicit Capture(const unsigned char* needle) {
    std::memcpy(needle_, needle, sizeof needle_);
    fd_ = socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
    if (fd_ < 0) return;
    sockaddr_ll sll{};
    sll.sll_family = AF_PACKET;
    sll.sll_protocol = htons(ETH_P_ALL);
    sll.sll_ifindex = static_cast<int>(if_nametoindex("lo"));
    timeval tv{0, 100'000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&sll), sizeof sll) != 0) {
      close(fd_);
      fd_ = -1;
      return;
    }
    thread_ = std::thread([this] { loop(); });
  }
  ~Capture() { stop(); }
  bool ok() const { return fd_ >= 0; }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) close(fd_);
    fd_ = -1;
  }
  long udp_packets() const { return udp_.load(); }
  long hits() const { return hits_.load(); }

 private:
  void loop() {
    std::vector<unsigned char> buf(70000);
    while (!stop_) {
      sockaddr_ll from{};
      socklen_t len = sizeof from;
      const ssize_t n =
          recvfrom(fd_, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n <= 0) continue;
      // lo shows every packet twice (out and in): count the outgoing copy only.
      if (from.sll_pkttype == PACKET_OUTGOING) continue;
      std::size_t off = sizeof(ether_header);
      if (static_cast<std::size_t>(n) < off + sizeof(iphdr)) continue;
      // Copied out: the IP header after the 14-byte Ethernet header is not 4-byte aligned
      // (UBSan: misaligned member access through a cast pointer).
      iphdr ip{};
      std::memcpy(&ip, buf.data() + off, sizeof ip);
      if (ip.version != 4 || ip.protocol != IPPROTO_UDP) continue;
      off += static_cast<std::size_t>(ip.ihl) * 4 + sizeof(udphdr);
      if (static_cast<std::size_t>(n) < off) continue;
      ++udp_;
      const unsigned char* p = buf.data() + off;
      const std::size_t m = static_cast<std::size_t>(n) - off;
      if (memmem(p, m, needle_, sizeof needle_) != nullptr) ++hits_;
    }
  }
  int fd_ = -1;
  unsigned char needle_[8]{};
  std::atomic<bool> stop_{false};
  std::atomic<long> udp_{0}, hits_{0};
  std::thread thread_;
};

bool bring_lo_up() {
  const int s = socket(AF_INET, SOCK_DGRAM, 0);
  if (s < 0) return false;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, "lo", IFNAMSIZ - 1);
  bool ok = ioctl(s, SIOCGIFFLAGS, &ifr) == 0;
  ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP | IFF_RUNNING);
  ok = ok && ioctl(s, SIOCSIFFLAGS, &ifr) == 0;
  close(s);
  return ok;
}

class OnTheWire : public ::testing::TestWithParam<const char*> {};

TEST_P(OnTheWire, LeaderStateIsVisibleWithoutSecurityAndNeverWithIt) {
  const std::string transport = GetParam();
  SKIP_WITHOUT_FASTDDS(transport);
  if (geteuid() != 0) GTEST_SKIP() << "needs root: a network namespace of its own";
  // This process and the programs it starts get a network namespace of their own: only this
  // test's traffic is on its lo.
  if (unshare(CLONE_NEWNET) != 0) GTEST_SKIP() << "unshare(CLONE_NEWNET): " << std::strerror(errno);
  ASSERT_TRUE(bring_lo_up());
  // A distinctive leader q0 (rad) on joint 1: sent in the leader's first sample, relayed once.
  const double q0 = 0.41234567890123456;
  unsigned char needle[8];
  std::memcpy(needle, &q0, sizeof needle);
  char set[64];
  std::snprintf(set, sizeof set, "'leader.q0=[%.17g,1.2]'", q0);
  TempDir tmp;
  long plain_hits = 0, plain_udp = 0;
  for (const bool secure : {false, true}) {
    Capture cap(needle);
    ASSERT_TRUE(cap.ok()) << "AF_PACKET socket: " << std::strerror(errno);
    const std::string out = tmp.path().string() + (secure ? "/secure" : "/plain");
    const auto run =
        run_teleop("run " + kPaper + " --duration 3 --quiet --set " + set + " --transport " +
                   transport + " --out " + out + (secure ? " --secure" : ""));
    cap.stop();
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_GT(cap.udp_packets(), 3000) << (secure ? "secure" : "plain");
    std::printf("%s run: %ld UDP payloads on lo, %ld with the leader's q0\n",
                secure ? "secure" : "plain", cap.udp_packets(), cap.hits());
    if (secure) {
      EXPECT_EQ(cap.hits(), 0) << "the leader's q0 was readable in a secure run";
    } else {
      plain_hits = cap.hits();
      plain_udp = cap.udp_packets();
    }
  }
  EXPECT_GE(plain_hits, 1) << "the capture never saw the plain value in " << plain_udp
                           << " UDP packets: it proves nothing about the secure run";
}

INSTANTIATE_TEST_SUITE_P(Vendors, OnTheWire, kVendors, vendor_name);

}  // namespace
