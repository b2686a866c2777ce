// The docker-compose demos' files (issue 4 and 15; docs/deploy.md "docker-compose demos"),
// without a Docker engine: Debian's `docker-compose config` (which parses, checks the schema
// and interpolates, without a daemon) and the contents checked against what the programs and
// deploy/docker/cyclonedds.xml need. Building and running them is the ctest compose_demo
// (scripts/compose-demo). Without the docker-compose binary the tests are skipped with the
// reason, never passed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::CommandResult;
using teleop::testing::run_command;
using teleop::testing::shell_quote;
using teleop::testing::TempDir;

const fs::path kDeploy = fs::path(TELEOP_SOURCE_DIR) / "deploy";

/// docker-compose on PATH, or empty.
std::string find_docker_compose() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  for (std::string d; std::getline(dirs, d, ':');) {
    const fs::path p = fs::path(d.empty() ? "." : d) / "docker-compose";
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return "";
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Every match of group 1 of re in text.
std::set<std::string> all(const std::string& text, const std::regex& re) {
  std::set<std::string> out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    out.insert((*it)[1].str());
  return out;
}

class DockerCompose : public ::testing::Test {
 protected:
  void SetUp() override {
    bin_ = find_docker_compose();
    if (bin_.empty())
      GTEST_SKIP() << "docker-compose is not installed (Debian package docker-compose, in "
                      "scripts/lib.sh's TELEOP_PACKAGES): the compose file is not validated";
  }
  /// `docker-compose -f FILE --project-directory deploy/ config`, without TELEOP_*
  /// variables of the caller's environment leaking into the interpolation.
  /// With override_file: `-f FILE -f OVERRIDE` (docker-compose merges the second into the first).
  CommandResult config(const fs::path& file, const fs::path& override_file = {}) const {
    if (override_file.empty()) return config_of(" -f ", file);
    return config_of(" -f " + shell_quote(file.string()) + " -f ", override_file);
  }
  CommandResult config_of(const std::string& files, const fs::path& file) const {
    return run_command(
        "env -u TELEOP_CONFIG -u TELEOP_DOMAIN -u TELEOP_DURATION "
        "-u TELEOP_START_AT -u TELEOP_ARGS -u TELEOP_OUT -u TELEOP_UID "
        "-u TELEOP_GID -u TELEOP_SUBNET -u TELEOP_BASE -u TELEOP_SECURITY -u TELEOP_KEYS "
        "-u TELEOP_RT_RUNTIME -u TELEOP_MEMLOCK -u TELEOP_PAIR0_SETS -u TELEOP_PAIR1_SETS "
        "-u TELEOP_LEADER_TRANSPORT -u TELEOP_CHANNEL_TRANSPORT -u TELEOP_FOLLOWER_TRANSPORT " +
        env_ +
        shell_quote(bin_) + files + shell_quote(file.string()) + " --project-directory " +
        shell_quote(kDeploy.string()) + " config");
  }
  std::string bin_;
  std::string env_;  ///< VAR=VALUE words for the interpolation, e.g. a transport per service
};

TEST_F(DockerCompose, ConfigAcceptsTheComposeFile) {
  const CommandResult r = config(kDeploy / "docker-compose.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* service : {"teleop-leader:", "teleop-channel:", "teleop-follower:"})
    EXPECT_NE(r.output.find(std::string("  ") + service), std::string::npos) << service;
  // One program per service, with the command line of the programs (issue 3).
  for (const char* role : {"leader", "channel", "follower"}) {
    const std::regex cmd(std::string("exec\\s+teleop-") + role +
                         "\\s+--config\\s+\\S+\\s+--domain\\s+\\S+\\s+--pair\\s+0\\s");
    EXPECT_TRUE(std::regex_search(r.output, cmd)) << role << "\n" << r.output;
  }
  EXPECT_TRUE(std::regex_search(r.output, std::regex("--out\\s+out"))) << r.output;
  EXPECT_NE(r.output.find("working_dir: /srv/teleop"), std::string::npos) << r.output;
  // CYCLONEDDS_URI set for every service, pointing at the mounted unicast config.
  size_t uris = 0;
  for (size_t p = r.output.find("CYCLONEDDS_URI: file:///etc/teleop/cyclonedds.xml");
       p != std::string::npos;
       p = r.output.find("CYCLONEDDS_URI: file:///etc/teleop/cyclonedds.xml", p + 1))
    ++uris;
  EXPECT_EQ(uris, 3u) << r.output;
  // Mounted: the scenarios (read-only), the DDS config and the output folder.
  EXPECT_NE(r.output.find("/config:/srv/teleop/config:ro"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("/deploy/docker/cyclonedds.xml:/etc/teleop/cyclonedds.xml:ro"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find(":/srv/teleop/out"), std::string::npos) << r.output;
  // The user-defined bridge network with its subnet.
  EXPECT_NE(r.output.find("driver: bridge"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("subnet: 172.28.0.0/24"), std::string::npos) << r.output;
}

// The Cyclone DDS peers are ${TELEOP_SUBNET}.N, expanded by Cyclone from the containers'
// environment: every static address of each demo must be one of them, on the demo's subnet.
TEST_F(DockerCompose, StaticAddressesAreTheCycloneDdsPeers) {
  const std::string xml = read(kDeploy / "docker" / "cyclonedds.xml");
  const std::set<std::string> peers = all(xml, std::regex("<Peer address=\"\\$\\{TELEOP_SUBNET\\}(\\.\\d+)\"/>"));
  EXPECT_EQ(all(xml, std::regex("<Peer address=\"([^\"]+)\"")).size(), peers.size())
      << "every peer is on ${TELEOP_SUBNET}\n" << xml;
  EXPECT_NE(xml.find("<NetworkInterface name=\"eth0\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << xml;
  for (const auto& [file, subnet, n] :
       {std::tuple<const char*, const char*, std::size_t>{"docker-compose.yml", "172.28.0", 3},
        {"docker-compose.two-pairs.yml", "172.28.1", 5}}) {
    const CommandResult r = config(kDeploy / file);
    ASSERT_EQ(r.code, 0) << file << "\n" << r.output;
    const std::set<std::string> addresses =
        all(r.output, std::regex("ipv4_address: (\\d+\\.\\d+\\.\\d+\\.\\d+)"));
    EXPECT_EQ(addresses.size(), n) << file << "\n" << r.output;
    for (const std::string& a : addresses) {
      EXPECT_EQ(a.rfind(std::string(subnet) + ".", 0), 0u) << file << ": " << a;
      EXPECT_EQ(peers.count(a.substr(std::string(subnet).size())), 1u)
          << file << ": " << a << " is not a peer of cyclonedds.xml";
    }
    EXPECT_NE(r.output.find(std::string("subnet: ") + subnet + ".0/24"), std::string::npos)
        << file;
    EXPECT_NE(r.output.find(std::string("TELEOP_SUBNET: ") + subnet), std::string::npos)
        << file << ": the containers must know the subnet, Cyclone expands it";
  }
}

// Real time where the host allows it: every service asks for SCHED_FIFO and locked memory.
TEST_F(DockerCompose, EveryServiceAsksForRealTime) {
  for (const char* file : {"docker-compose.yml", "docker-compose.two-pairs.yml"}) {
    const CommandResult r = config(kDeploy / file);
    ASSERT_EQ(r.code, 0) << file << "\n" << r.output;
    const std::size_t services = all(r.output, std::regex("\n  (teleop-[a-z0-9-]+):")).size();
    auto count = [&](const std::string& what) {
      std::size_t c = 0;
      for (std::size_t p = r.output.find(what); p != std::string::npos; p = r.output.find(what, p + 1))
        ++c;
      return c;
    };
    EXPECT_EQ(count("- SYS_NICE"), services) << file;
    EXPECT_EQ(count("- IPC_LOCK"), services) << file;
    EXPECT_EQ(count("cpu_rt_runtime: 150000"), services - 1) << file << ": the endpoints";
    EXPECT_EQ(count("cpu_rt_runtime: 300000"), 1u) << file << ": the channel";
    EXPECT_EQ(count("rtprio: 0"), services) << file << ": the hard limit here, see the file";
  }
}

TEST_F(DockerCompose, TwoPairsThroughOneChannel) {
  const CommandResult r = config(kDeploy / "docker-compose.two-pairs.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* service : {"teleop-leader:", "teleop-follower:", "teleop-leader-1:",
                              "teleop-follower-1:", "teleop-channel:"})
    EXPECT_NE(r.output.find(std::string("  ") + service), std::string::npos) << service;
  EXPECT_TRUE(std::regex_search(r.output, std::regex("--pair\\s+0\\s+--pair\\s+1"))) << r.output;
  EXPECT_NE(r.output.find("--pair-set"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("config/profiles/transatlantic.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("config/profiles/geo-satellite.json"), std::string::npos) << r.output;
}

/// The interpolated `config` of a compose file given TELEOP_LEADER_TRANSPORT=fastdds and
/// TELEOP_FOLLOWER_TRANSPORT=fastdds: those two, and the channel on its default, cyclonedds.
void expect_fast_endpoints_cyclone_channel(const std::string& output) {
  EXPECT_NE(output.find("TELEOP_LEADER_TRANSPORT: fastdds"), std::string::npos) << output;
  EXPECT_NE(output.find("TELEOP_CHANNEL_TRANSPORT: cyclonedds"), std::string::npos) << output;
  EXPECT_NE(output.find("TELEOP_FOLLOWER_TRANSPORT: fastdds"), std::string::npos) << output;
}

// Two pairs with a transport per role: both leaders take TELEOP_LEADER_TRANSPORT (the endpoint
// command reads the variable of its own role, $0), the channel its own, and every program is
// started with --transport after its Fast DDS profile was made.
TEST_F(DockerCompose, TwoPairsChooseATransportPerRole) {
  env_ = "TELEOP_LEADER_TRANSPORT=fastdds TELEOP_FOLLOWER_TRANSPORT=fastdds ";
  const CommandResult r = config(kDeploy / "docker-compose.two-pairs.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_fast_endpoints_cyclone_channel(r.output);
  // `config` folds long commands over lines: compare with the white space collapsed.
  const std::string text = std::regex_replace(r.output, std::regex("\\s+"), " ");
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("eval \"TELEOP_TRANSPORT=\\$$TELEOP_$$(echo \"$$role\" | tr a-z A-Z)_TRANSPORT\"; "
                  ". /etc/teleop/fastdds-profile.sh; mkdir -p out/pair-$$pair; "),
            4u)
      << "the four endpoint services\n" << text;
  EXPECT_EQ(count("exec teleop-$$role --config \"$$TELEOP_CONFIG\" --domain \"$$TELEOP_DOMAIN\" "
                  "--pair $$pair --transport \"$$TELEOP_TRANSPORT\""),
            4u)
      << text;
  EXPECT_EQ(count("TELEOP_TRANSPORT=$$TELEOP_CHANNEL_TRANSPORT; . /etc/teleop/fastdds-profile.sh;"), 1u)
      << text;
  EXPECT_EQ(count("--pair 0 --pair 1 --transport \"$$TELEOP_TRANSPORT\""), 1u) << text;
  EXPECT_EQ(count("fastdds-profile.sh:/etc/teleop/fastdds-profile.sh:ro"), 5u) << text;
}

// The secure demo: each service mounts one identity folder, its own, and nothing of the PKI.
TEST_F(DockerCompose, SecureDemoMountsOnlyEachServicesOwnIdentity) {
  const CommandResult r = config(kDeploy / "docker-compose.yml", kDeploy / "docker-compose.secure.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::set<std::string> mounts = all(r.output, std::regex("- (\\S+):/etc/teleop/pki:ro"));
  std::set<std::string> roles;
  for (const std::string& m : mounts) roles.insert(fs::path(m).filename().string());
  EXPECT_EQ(roles, (std::set<std::string>{"leader", "channel", "follower"})) << r.output;
  std::size_t n = 0;
  for (std::size_t p = r.output.find("TELEOP_SECURITY: /etc/teleop/pki"); p != std::string::npos;
       p = r.output.find("TELEOP_SECURITY: /etc/teleop/pki", p + 1))
    ++n;
  EXPECT_EQ(n, 3u) << r.output;
  EXPECT_EQ(r.output.find("ca/"), std::string::npos) << "no CA folder mounted\n" << r.output;
}

// Demo "mixed" (docs/deploy.md): each service's --transport from its own variable, cyclonedds
// by default; a service on fastdds fills config/dds/fastdds-lan.xml's placeholders with its own
// address and the fixed addresses .11/.12/.13, which must be the leader's, channel's and
// follower's.
TEST_F(DockerCompose, EachServiceChoosesItsTransport) {
  const CommandResult defaults = config(kDeploy / "docker-compose.yml");
  ASSERT_EQ(defaults.code, 0) << defaults.output;
  for (const char* role : {"LEADER", "CHANNEL", "FOLLOWER"})
    EXPECT_NE(defaults.output.find(std::string("TELEOP_") + role + "_TRANSPORT: cyclonedds"),
              std::string::npos)
        << role << "\n" << defaults.output;
  env_ = "TELEOP_LEADER_TRANSPORT=fastdds TELEOP_FOLLOWER_TRANSPORT=fastdds ";
  const CommandResult r = config(kDeploy / "docker-compose.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_fast_endpoints_cyclone_channel(r.output);
  // Each service's part of the output (services are printed in order, each "  NAME:").
  auto service_text = [&](const std::string& service) {
    const std::size_t at = r.output.find("\n  " + service + ":\n");
    if (at == std::string::npos) return std::string();
    const std::size_t end = r.output.find("\n  teleop-", at + 1);
    return r.output.substr(at, end == std::string::npos ? std::string::npos : end - at);
  };
  const std::string xml = read(fs::path(TELEOP_SOURCE_DIR) / "config" / "dds" / "fastdds-lan.xml");
  const std::string profile = read(kDeploy / "docker" / "fastdds-profile.sh");
  // Filled by scripts/dds-profile, mounted beside it (the one way a profile is filled).
  EXPECT_NE(profile.find("/etc/teleop/dds-profile config/dds/fastdds-lan.xml /tmp/teleop-fastdds.xml"),
            std::string::npos)
      << profile;
  EXPECT_NE(profile.find("export TELEOP_FASTDDS_PROFILES=/tmp/teleop-fastdds.xml"),
            std::string::npos)
      << profile;
  EXPECT_NE(xml.find("<address>OWN_IP</address>"), std::string::npos) << xml;
  for (const auto& [role, placeholder, suffix] :
       {std::tuple<const char*, const char*, const char*>{"leader", "LEADER_IP", ".11"},
        {"channel", "CHANNEL_IP", ".12"},
        {"follower", "FOLLOWER_IP", ".13"}}) {
    const std::string text = service_text(std::string("teleop-") + role);
    ASSERT_FALSE(text.empty()) << role << "\n" << r.output;
    std::string upper(role);
    for (char& c : upper) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    // `config` folds long commands over lines: the order checked with white space collapsed.
    const std::string command = std::regex_replace(text, std::regex("\\s+"), " ");
    const std::size_t chosen = command.find("TELEOP_TRANSPORT=$$TELEOP_" + upper + "_TRANSPORT;");
    const std::size_t made = command.find(". /etc/teleop/fastdds-profile.sh;");
    const std::size_t exec = command.find(std::string("exec teleop-") + role + " ");
    const std::size_t option = command.find("--transport \"$$TELEOP_TRANSPORT\"");
    EXPECT_TRUE(chosen != std::string::npos && made != std::string::npos &&
                exec != std::string::npos && option != std::string::npos && chosen < made &&
                made < exec && exec < option)
        << role << "\n" << text;
    EXPECT_NE(text.find("fastdds-profile.sh:/etc/teleop/fastdds-profile.sh:ro"),
              std::string::npos)
        << role << "\n" << text;
    EXPECT_NE(text.find("scripts/dds-profile:/etc/teleop/dds-profile:ro"), std::string::npos)
        << role << "\n" << text;
    // The Fast DDS profile's peer placeholder of this role is this service's fixed address.
    EXPECT_NE(xml.find(std::string("<address>") + placeholder + "</address>"), std::string::npos)
        << placeholder;
    EXPECT_NE(profile.find(std::string("\"") + placeholder + "=$TELEOP_SUBNET" + suffix + "\""),
              std::string::npos)
        << placeholder << "\n" << profile;
    EXPECT_NE(text.find(std::string("ipv4_address: 172.28.0") + suffix + "\n"), std::string::npos)
        << role << " is not at " << suffix << "\n" << text;
  }
}

TEST_F(DockerCompose, ConfigRejectsABrokenCopy) {
  // The same file with one misspelt key: `docker-compose config` really validates.
  TempDir dir;
  ASSERT_FALSE(dir.path().empty());
  std::string text = read(kDeploy / "docker-compose.yml");
  const size_t at = text.find("ipv4_address");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "ipv4_adress");
  const fs::path broken = dir.path() / "docker-compose.yml";
  std::ofstream(broken) << text;
  const CommandResult r = config(broken);
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("ipv4_adress"), std::string::npos) << r.output;
}

// deploy/docker/Dockerfile: two stages from one ARG BASE; the build stage installs the
// project's build packages, the image that runs none of the -dev packages.
TEST(DockerFiles, MultiStageFromOneBaseWithTheProjectsPackages) {
  const std::string df = read(kDeploy / "docker" / "Dockerfile");
  EXPECT_NE(df.find("ARG BASE=debian:bookworm"), std::string::npos);
  const std::size_t build = df.find("FROM ${BASE} AS build");
  ASSERT_NE(build, std::string::npos);
  const std::size_t run = df.find("FROM ${BASE}\n", build + 1);
  ASSERT_NE(run, std::string::npos) << "a second stage from the same base";
  const std::string build_stage = df.substr(build, run - build), run_stage = df.substr(run);
  // The -dev packages and cmake of scripts/lib.sh's TELEOP_PACKAGES, in the build stage.
  const std::string lib = read(fs::path(TELEOP_SOURCE_DIR) / "scripts" / "lib.sh");
  std::stringstream lines(lib);
  std::string list;
  bool in = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("TELEOP_PACKAGES=(", 0) == 0) {
      in = true;
      continue;
    }
    if (!in) continue;
    if (line.rfind(")", 0) == 0) break;
    list += " " + line.substr(0, line.find('#'));  // bash comments
  }
  std::stringstream pkgs(list);
  int n = 0;
  for (std::string p; pkgs >> p;) {
    const bool dev = p.size() > 4 && p.compare(p.size() - 4, 4, "-dev") == 0;
    if (!dev && p != "cmake" && p != "pkg-config") continue;
    if (p == "libgtest-dev" || p == "libbenchmark-dev") continue;  // no tests in the image
    EXPECT_NE(build_stage.find(" " + p), std::string::npos) << p << " is not in the build stage";
    ++n;
  }
  EXPECT_GE(n, 6);
  EXPECT_EQ(run_stage.find("-dev"), std::string::npos) << "a -dev package in the image\n" << run_stage;
  EXPECT_NE(run_stage.find("COPY --from=build /opt/teleop /opt/teleop"), std::string::npos);
  EXPECT_NE(run_stage.find("libddsc0debian"), std::string::npos);
  // The build context: no build folder, output or .git in it.
  const std::string ignore = read(fs::path(TELEOP_SOURCE_DIR) / ".dockerignore");
  for (const char* p : {"\n.git\n", "\nbuild\n", "\nbuild-*\n", "\nout\n"})
    EXPECT_NE(ignore.find(p), std::string::npos) << p;
}

}  // namespace
