// The PKI of DDS Security without DDS (issue 13; docs/security.md): what `teleop pki init`
// writes passes `teleop pki check`, each program's permissions are exactly what it uses, and
// every spoiled credential is caught with the file and the reason.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <tuple>

#include "security_support.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/security/pki.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
namespace sec = teleop::security;
using teleop::testing::TempDir;

TEST(Pki, InitThenCheckFindsNothingAndTheCliAgrees) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::PkiOptions o;
  o.pairs = 2;
  const auto ids = sec::init_pki(dir, o);
  EXPECT_EQ(ids, (std::vector<std::string>{"leader-0", "follower-0", "device-leader-0",
                                           "device-follower-0", "leader-1", "follower-1",
                                           "device-leader-1", "device-follower-1", "channel",
                                           "monitor", "recorder"}));
  std::vector<std::string> checked;
  EXPECT_EQ(sec::check_pki(dir, checked), std::vector<std::string>{});
  EXPECT_EQ(checked.size(), 11u);
  // The CA keys are kept apart from what a machine receives, and no key is world-readable.
  EXPECT_TRUE(fs::exists(fs::path(dir) / "ca" / "identity_ca.key.pem"));
  const auto perms = fs::status(fs::path(dir) / "leader-0.key.pem").permissions();
  EXPECT_EQ(perms & (fs::perms::group_all | fs::perms::others_all), fs::perms::none);
  const auto chk = teleop::testing::run_teleop("pki check " + dir);
  EXPECT_EQ(chk.code, 0) << chk.output;
  EXPECT_NE(chk.output.find("all good"), std::string::npos) << chk.output;
}

// The S/MIME documents are the standard form: OpenSSL's own command verifies them against the
// permissions CA (skipped where the openssl command is missing).
TEST(Pki, SignedDocumentsVerifyWithTheOpensslCommand) {
  if (teleop::testing::run_command("command -v openssl").code != 0) GTEST_SKIP() << "no openssl";
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::init_pki(dir, {});
  for (const char* doc : {"governance.p7s", "leader-0.permissions.p7s"}) {
    const auto r =
        teleop::testing::run_command("openssl smime -verify -text -in " + dir + "/" + doc +
                                     " -CAfile " + dir + "/permissions_ca.pem -out /dev/null 2>&1");
    EXPECT_EQ(r.code, 0) << doc << ": " << r.output;
  }
  const auto v = teleop::testing::run_command("openssl verify -CAfile " + dir +
                                              "/identity_ca.pem " + dir + "/channel.cert.pem");
  EXPECT_EQ(v.code, 0) << v.output;
}

TEST(Pki, EachProgramIsGrantedExactlyWhatItUses) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::PkiOptions o;
  o.pairs = 2;
  sec::init_pki(dir, o);
  sec::CheckOptions exact;
  exact.exact = true;
  exact.domain = 7;
  // Its own needs: fine. Another pair's: refused, naming what is missing.
  EXPECT_NO_THROW(sec::check_identity(sec::identity_files(dir, "leader-1"), "leader-1",
                                      sec::leader_access(1), exact));
  try {
    sec::check_identity(sec::identity_files(dir, "leader-1"), "leader-1", sec::leader_access(0),
                        exact);
    ADD_FAILURE() << "leader-1's permissions allowed pair 0";
  } catch (const sec::SecurityError& e) {
    EXPECT_NE(e.reason().find(
                  "does not grant what the program needs: publish teleop/leader/state in partition "
                  "teleop-pair-0"),
              std::string::npos)
        << e.what();
  }
  // Less than it was granted, checked exactly: the grant is too wide.
  std::vector<sec::TopicAccess> fewer = sec::follower_access(0);
  fewer.pop_back();
  try {
    sec::check_identity(sec::identity_files(dir, "follower-0"), "follower-0", fewer, exact);
    ADD_FAILURE() << "an over-wide grant passed the exact check";
  } catch (const sec::SecurityError& e) {
    EXPECT_NE(e.reason().find("grants more than the program needs: publish teleop/status"),
              std::string::npos)
        << e.what();
  }
  // The leader's grant: its state out, the follower's delayed state in, status; nothing else.
  const std::string xml = teleop::testing::slurp(fs::path(dir) / "leader-0.permissions.xml");
  EXPECT_NE(xml.find("<topic>teleop/leader/state</topic>"), std::string::npos);
  EXPECT_EQ(xml.find("teleop/follower/state<"), std::string::npos);
  EXPECT_EQ(xml.find("teleop-pair-1"), std::string::npos);
  EXPECT_EQ(xml.find('*'), std::string::npos);
  // The channel serves both pairs: four state topics per pair plus stats and status.
  EXPECT_EQ(sec::channel_access({0, 1}).size(), 10u);
  // The recorder reads the four state topics of both pairs, status and stats, and the nine
  // device-boundary topics of each pair, exactly, and may publish nothing: its permissions
  // have no <publish> at all.
  EXPECT_NO_THROW(sec::check_identity(sec::identity_files(dir, "recorder"), "recorder",
                                      sec::recorder_access({0, 1}), exact));
  EXPECT_EQ(sec::recorder_access({0, 1}).size(), 28u);
  // Under another device namespace the recorder reads that namespace's boundary topics.
  int in_lab = 0;
  for (const sec::TopicAccess& a : sec::recorder_access({0}, "/lab/cell_1"))
    if (a.topic.rfind("rt/", 0) == 0) {
      EXPECT_EQ(a.topic.rfind("rt/lab/cell_1/pair0/", 0), 0u) << a.topic;
      ++in_lab;
    }
  EXPECT_EQ(in_lab, 9);
  const std::string rec = teleop::testing::slurp(fs::path(dir) / "recorder.permissions.xml");
  EXPECT_NE(rec.find("<topic>rt/teleop/pair1/follower/measured_cf</topic>"), std::string::npos)
      << rec;
  EXPECT_NE(rec.find("<subscribe>"), std::string::npos) << rec;
  EXPECT_EQ(rec.find("<publish>"), std::string::npos) << rec;
  // A domain outside the documents' range.
  sec::CheckOptions far = exact;
  far.domain = 231;
  EXPECT_THROW(sec::check_identity(sec::identity_files(dir, "leader-0"), "leader-0",
                                   sec::leader_access(0), far),
               sec::SecurityError);
}

// A device's identity may write its side's measured state (the follower's also the wrench)
// and operating state and read its commands, its own rt/ topics only (docs/security.md); the
// endpoint of that side holds the other end of each.
TEST(Pki, EachDeviceIsGrantedOnlyItsSidesBoundaryTopics) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::PkiOptions two_pairs;
  two_pairs.pairs = 2;
  sec::init_pki(dir, two_pairs);
  const sec::CheckOptions exact{7, true};
  const std::vector<sec::TopicAccess> dev = sec::device_access("follower", 0);
  ASSERT_EQ(dev.size(), 4u);
  EXPECT_EQ(dev[0].describe(),
            "publish rt/teleop/pair0/follower/measured_js in the default "
            "partition");
  EXPECT_EQ(dev[3].describe(),
            "subscribe rt/teleop/pair0/follower/servo_jf in the default "
            "partition");
  EXPECT_EQ(sec::device_access("leader", 1).size(), 3u);  // no measured_cf at the leader
  EXPECT_NO_THROW(sec::check_identity(sec::identity_files(dir, "device-follower-0"),
                                      "device-follower-0", dev, exact));
  // Not the other side's, not another pair's, and nothing of the channel's topics.
  EXPECT_THROW(sec::check_identity(sec::identity_files(dir, "device-follower-0"),
                                   "device-follower-0", sec::device_access("leader", 0), exact),
               sec::SecurityError);
  EXPECT_THROW(sec::check_identity(sec::identity_files(dir, "device-leader-1"), "device-leader-1",
                                   sec::device_access("leader", 0), exact),
               sec::SecurityError);
  const std::string xml =
      teleop::testing::slurp(fs::path(dir) / "device-follower-0.permissions.xml");
  EXPECT_NE(xml.find("<topic>rt/teleop/pair0/follower/measured_cf</topic>"), std::string::npos);
  EXPECT_EQ(xml.find("teleop/follower/state"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("pair0/leader"), std::string::npos) << xml;
  EXPECT_EQ(xml.find('*'), std::string::npos);
  // The follower endpoint reads the measured state and writes the commands of its side only.
  const std::vector<sec::TopicAccess> ep = sec::follower_access(0);
  const auto has = [&](sec::Access a, const std::string& topic) {
    return std::find(ep.begin(), ep.end(), sec::TopicAccess{a, topic, ""}) != ep.end();
  };
  EXPECT_TRUE(has(sec::Access::kSubscribe, "rt/teleop/pair0/follower/measured_js"));
  EXPECT_TRUE(has(sec::Access::kSubscribe, "rt/teleop/pair0/follower/measured_cf"));
  EXPECT_TRUE(has(sec::Access::kPublish, "rt/teleop/pair0/follower/servo_jf"));
  EXPECT_FALSE(has(sec::Access::kPublish, "rt/teleop/pair0/leader/servo_jf"));
  EXPECT_NO_THROW(
      sec::check_identity(sec::identity_files(dir, "follower-0"), "follower-0", ep, exact));
  EXPECT_EQ(sec::access_of("device-leader-1", 2), sec::device_access("leader", 1));
}

// `pki init --device-namespace`: the endpoints' and devices' grants name the boundary's topics
// under that namespace and no other; pki check and pki renew keep to it (DIR/device_namespace);
// a namespace that is not one is refused with exit 2 naming the option.
TEST(PkiCli, DeviceNamespaceNamesTheBoundaryTopicsOfEveryGrant) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  const auto init =
      teleop::testing::run_teleop("pki init " + dir + " --device-namespace /lab/cell_1");
  ASSERT_EQ(init.code, 0) << init.output;
  EXPECT_NE(init.output.find("under /lab/cell_1"), std::string::npos) << init.output;
  EXPECT_EQ(sec::pki_device_namespace(dir), "/lab/cell_1");
  const sec::CheckOptions exact{7, true};
  for (const auto& [id, mine, other] :
       {std::tuple{"device-follower-0", sec::device_access("follower", 0, "/lab/cell_1"),
                   sec::device_access("follower", 0)},
        std::tuple{"leader-0", sec::leader_access(0, "/lab/cell_1"), sec::leader_access(0)}}) {
    SCOPED_TRACE(id);
    EXPECT_NO_THROW(sec::check_identity(sec::identity_files(dir, id), id, mine, exact));
    EXPECT_THROW(sec::check_identity(sec::identity_files(dir, id), id, other, exact),
                 sec::SecurityError);
  }
  const std::string xml =
      teleop::testing::slurp(fs::path(dir) / "device-follower-0.permissions.xml");
  EXPECT_NE(xml.find("<topic>rt/lab/cell_1/pair0/follower/measured_js</topic>"), std::string::npos);
  EXPECT_EQ(xml.find("rt/teleop/"), std::string::npos) << xml;
  const auto chk = teleop::testing::run_teleop("pki check " + dir);
  EXPECT_EQ(chk.code, 0) << chk.output;
  ASSERT_EQ(teleop::testing::run_teleop("pki renew " + dir + " device-leader-0").code, 0);
  EXPECT_NO_THROW(sec::check_identity(sec::identity_files(dir, "device-leader-0"),
                                      "device-leader-0",
                                      sec::device_access("leader", 0, "/lab/cell_1"), exact));
  const auto bad = teleop::testing::run_teleop("pki init " + (tmp.path() / "x").string() +
                                               " --device-namespace lab/9");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--device-namespace"), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("ROS 2 namespace"), std::string::npos) << bad.output;
}

TEST(Pki, CheckRejectsAGovernanceBelowThePolicy) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::PkiOptions o;
  o.data = sec::DataProtection::kSign;  // the measuring variant: payload readable
  sec::init_pki(dir, o);
  std::vector<std::string> ids;
  const auto problems = sec::check_pki(dir, ids);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("governance.p7s: <data_protection_kind> of teleop/leader/state is "
                             "'SIGN', the policy is ENCRYPT"),
            std::string::npos)
      << problems[0];
}

// The command line: init refuses to overwrite a PKI (its CA keys) without --force; export
// gives a machine its six files and exactly one private key, its own.
TEST(PkiCli, InitKeepsAnExistingPkiAndExportCopiesOneKey) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  ASSERT_EQ(teleop::testing::run_teleop("pki init " + dir + " --days 2").code, 0);
  const std::string ca_key = teleop::testing::slurp(fs::path(dir) / "ca" / "identity_ca.key.pem");
  const auto again = teleop::testing::run_teleop("pki init " + dir);
  EXPECT_EQ(again.code, 2) << again.output;
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  EXPECT_EQ(teleop::testing::slurp(fs::path(dir) / "ca" / "identity_ca.key.pem"), ca_key);
  const std::string out = (tmp.path() / "A").string();
  const auto ex = teleop::testing::run_teleop("pki export " + dir + " leader-0 " + out);
  ASSERT_EQ(ex.code, 0) << ex.output;
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"governance.p7s", "identity_ca.pem",
                                             "leader-0.cert.pem", "leader-0.key.pem",
                                             "leader-0.permissions.p7s", "permissions_ca.pem"}));
  // The exported directory alone is enough for the leader's check.
  sec::CheckOptions co;
  co.domain = 3;
  EXPECT_NO_THROW(sec::check_identity(sec::identity_files(out, "leader-0"), "leader-0",
                                      sec::leader_access(0), co));
  // Rotation: a renewed leader key replaces the old one, the rest of the PKI stays valid.
  const std::string old_key = teleop::testing::slurp(fs::path(dir) / "leader-0.key.pem");
  const auto rn = teleop::testing::run_teleop("pki renew " + dir + " leader-0 --days 5");
  ASSERT_EQ(rn.code, 0) << rn.output;
  EXPECT_NE(teleop::testing::slurp(fs::path(dir) / "leader-0.key.pem"), old_key);
  EXPECT_EQ(teleop::testing::run_teleop("pki check " + dir).code, 0);
  const auto bad = teleop::testing::run_teleop("pki check " + (tmp.path() / "nothing").string());
  EXPECT_EQ(bad.code, 1) << bad.output;
}

// --- key hygiene (issue 22) ---------------------------------------------------------------

struct Created {
  unsigned mode;
  std::string path;
};

// What `command` created under `dir`, each with its mode at the moment it existed (the
// LD_PRELOAD probe create_mode_probe.cpp), run with umask `umask`.
std::vector<Created> created_under(const std::string& dir, const std::string& command,
                                   const char* umask, const fs::path& log) {
  const auto r = teleop::testing::run_command(std::string("umask ") + umask +
                                              " && TELEOP_CREATE_PROBE_LOG=" + log.string() +
                                              " LD_PRELOAD=" + TELEOP_CREATE_PROBE + " " + command);
  EXPECT_EQ(r.code, 0) << command << "\n" << r.output;
  std::vector<Created> out;
  std::istringstream in(teleop::testing::slurp(log));
  std::string mode, path;
  while (in >> mode >> path)
    if (path.rfind(dir, 0) == 0)
      out.push_back({static_cast<unsigned>(std::stoul(mode, nullptr, 8)), path});
  return out;
}

bool is_key(const std::string& path) {
  return path.size() > 8 && path.compare(path.size() - 8, 8, ".key.pem") == 0;
}

// Keys 0600, directories 0700, everything else 0644: at creation (`made`) and at the end (a walk
// of dir), whatever the umask.
void expect_hygienic(const std::string& dir, const std::vector<Created>& made,
                     std::size_t keys_expected) {
  std::size_t keys = 0;
  for (const Created& c : made) {
    const unsigned want = fs::is_directory(c.path) ? 0700u : is_key(c.path) ? 0600u : 0644u;
    EXPECT_EQ(c.mode, want) << c.path << " was created with mode " << std::oct << c.mode;
    keys += is_key(c.path) ? 1 : 0;
  }
  EXPECT_EQ(keys, keys_expected) << "the probe saw " << made.size() << " creations";
  struct stat st {};
  ASSERT_EQ(::stat(dir.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0700u) << dir;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    ASSERT_EQ(::stat(e.path().c_str(), &st), 0);
    const unsigned want = e.is_directory() ? 0700u : is_key(e.path().string()) ? 0600u : 0644u;
    EXPECT_EQ(st.st_mode & 07777, want) << e.path() << " ends with mode " << std::oct << st.st_mode;
  }
}

// An unprivileged reader polling the directory got 11 of 30 keys over five runs while pki init
// opened them 0666 and chmod-ed them afterwards: every file is now created with its final mode.
TEST(PkiHygiene, InitAndExportCreateEveryKeyOwnerOnlyFromItsFirstByteWhateverTheUmask) {
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
  // Preloaded ahead of the sanitizer's runtime, the probe's dlsym() runs before that runtime
  // is initialised: `teleop pki init` died with SIGSEGV under ASan in CI's sanitizer phase. The
  // ordinary build runs this test.
  GTEST_SKIP() << "the LD_PRELOAD probe runs in the ordinary build only, not under a sanitizer";
#endif
  for (const char* umask : {"000", "022"}) {
    SCOPED_TRACE(std::string("umask ") + umask);
    TempDir tmp;
    const std::string dir = (tmp.path() / "pki").string();
    const std::string teleop = std::string(TELEOP_BIN_DIR) + "/teleop";
    // One pair: leader-0, follower-0, device-leader-0, device-follower-0, channel, monitor,
    // recorder and the two CA keys.
    expect_hygienic(
        dir, created_under(dir, teleop + " pki init " + dir, umask, tmp.path() / "a.log"), 9);
    const std::string out = (tmp.path() / "A").string();
    expect_hygienic(out,
                    created_under(out, teleop + " pki export " + dir + " leader-0 " + out, umask,
                                  tmp.path() / "b.log"),
                    1);
    const auto chk = teleop::testing::run_teleop("pki check " + dir);
    EXPECT_EQ(chk.code, 0) << chk.output;
    EXPECT_NE(chk.output.find("all good"), std::string::npos) << chk.output;
  }
}

// pki check refuses a key others can read and a directory others can write, naming the file and
// the mode (a CA key, an identity key, the PKI directory, ca/); the programs' check refuses
// the same (Cases/PkiBad.*/key_readable_by_others, Cases/BadCredentials.*).
TEST(PkiHygiene, CheckRefusesKeysReadableAndDirectoriesWritableByOthers) {
  struct Spoil {
    const char* file;  // relative to the PKI directory ("" = the directory)
    fs::perms perms;
    const char* reason;
  };
  const fs::perms rw = fs::perms::owner_read | fs::perms::owner_write;
  for (const Spoil& sp :
       {Spoil{"leader-0.key.pem", rw | fs::perms::group_read | fs::perms::others_read,
              "the private key is accessible by others (mode 0644)"},
        Spoil{"ca/identity_ca.key.pem", rw | fs::perms::group_read,
              "the private key is accessible by others (mode 0640)"},
        Spoil{"", fs::perms::all, "the directory is writable by others (mode 0777)"},
        Spoil{"ca", fs::perms::owner_all | fs::perms::group_all,
              "the directory is writable by others (mode 0770)"}}) {
    SCOPED_TRACE(sp.file);
    TempDir tmp;
    const std::string dir = (tmp.path() / "pki").string();
    sec::init_pki(dir, {});
    const std::string spoiled = *sp.file ? dir + "/" + sp.file : dir;
    fs::permissions(spoiled, sp.perms);
    const auto chk = teleop::testing::run_teleop("pki check " + dir);
    EXPECT_EQ(chk.code, 1) << chk.output;
    EXPECT_NE(chk.output.find("FAIL " + spoiled + ": " + sp.reason), std::string::npos)
        << chk.output;
  }
  // The directory, as a program sees it: refused before the participant exists.
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::init_pki(dir, {});
  fs::permissions(dir, fs::perms::all);
  try {
    sec::check_identity(sec::identity_files(dir, "leader-0"), "leader-0", sec::leader_access(0));
    ADD_FAILURE() << "a world-writable credentials directory passed";
  } catch (const sec::SecurityError& e) {
    EXPECT_EQ(e.file(), dir);
    EXPECT_NE(e.reason().find("writable by others (mode 0777)"), std::string::npos) << e.what();
  }
}

// Credentials valid now that expire soon: a warning (exit 0) naming the file, or none when
// they outlast the horizon.
TEST(PkiHygiene, CheckWarnsAboutCredentialsThatExpireWithinTheHorizon) {
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  sec::PkiOptions o;
  o.valid_seconds = 1800;
  sec::init_pki(dir, o);
  const auto soon = teleop::testing::run_teleop("pki check " + dir);
  EXPECT_EQ(soon.code, 0) << soon.output;
  for (const char* id : {"leader-0", "follower-0", "device-leader-0", "device-follower-0",
                         "channel", "monitor", "recorder"})
    EXPECT_NE(soon.output.find("WARN " + dir + "/" + id + ".cert.pem: expires at "),
              std::string::npos)
        << id << "\n"
        << soon.output;
  EXPECT_NE(soon.output.find("before the end of the next 24 h"), std::string::npos) << soon.output;
  EXPECT_NE(soon.output.find("0 problem(s), 7 warning(s)"), std::string::npos) << soon.output;
  const auto later = teleop::testing::run_teleop("pki check " + dir + " --warn-days 0.01");
  EXPECT_EQ(later.code, 0) << later.output;
  EXPECT_NE(later.output.find("all good"), std::string::npos) << later.output;
  EXPECT_EQ(later.output.find("WARN"), std::string::npos) << later.output;
}

// The config's security block: a directory relative to the config file; nothing else in it.
TEST(PkiConfig, SecurityDirIsResolvedAgainstTheConfigFolder) {
  nlohmann::json j = nlohmann::json::parse(
      teleop::testing::slurp(fs::path(TELEOP_SOURCE_DIR) / "config" / "paper.json"));
  EXPECT_EQ(teleop::config::parse_scenario(j, "/etc/teleop").security.dir, "");
  j["security"] = {{"dir", "pki"}};
  EXPECT_EQ(teleop::config::parse_scenario(j, "/etc/teleop").security.dir, "/etc/teleop/pki");
  j["security"] = {{"dir", "/srv/pki"}};
  EXPECT_EQ(teleop::config::parse_scenario(j, "/etc/teleop").security.dir, "/srv/pki");
  j["security"] = {{"dir", "pki"}, {"identity", "leader-0"}};
  EXPECT_THROW(teleop::config::parse_scenario(j, "."), teleop::config::ConfigError);
  j["security"] = {{"directory", "pki"}};
  EXPECT_THROW(teleop::config::parse_scenario(j, "."), teleop::config::ConfigError);
}

class PkiBad : public ::testing::TestWithParam<teleop::testing::BadCredential> {};

TEST_P(PkiBad, IsCaughtWithTheFileAndTheReason) {
  const auto& c = GetParam();
  TempDir tmp;
  const std::string dir = (tmp.path() / "pki").string();
  teleop::testing::make_bad_pki(dir, (tmp.path() / "other").string(), c.name);
  try {
    sec::CheckOptions co;
    co.domain = 5;
    sec::check_identity(sec::identity_files(dir, "leader-0"), "leader-0", sec::leader_access(0),
                        co);
    ADD_FAILURE() << c.name << " passed";
  } catch (const sec::SecurityError& e) {
    EXPECT_EQ(fs::path(e.file()).filename().string(), c.file) << e.what();
    EXPECT_NE(e.reason().find(c.reason), std::string::npos) << e.what();
  }
  // pki check finds it too; the other identities stay fine.
  std::vector<std::string> ids;
  const auto problems = sec::check_pki(dir, ids);
  ASSERT_FALSE(problems.empty()) << c.name;
  EXPECT_TRUE(std::any_of(problems.begin(), problems.end(), [&](const std::string& p) {
    return p.find(c.file) != std::string::npos;
  })) << problems.front();
}

INSTANTIATE_TEST_SUITE_P(Cases, PkiBad, ::testing::ValuesIn(teleop::testing::bad_credentials()),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
