// The docker-compose demo (issue 4; docs/deploy.md "docker-compose"). There is no
// Docker engine here, so the compose file is validated with Debian's `docker-compose
// config` (which parses, checks the schema and interpolates, without a daemon), and its
// contents are checked against what the programs and deploy/docker/cyclonedds.xml need.
// Without the docker-compose binary the tests are skipped with the reason, never passed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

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
  CommandResult config(const fs::path& file) const {
    return run_command(
        "env -u TELEOP_CONFIG -u TELEOP_DOMAIN -u TELEOP_DURATION "
        "-u TELEOP_START_AT -u TELEOP_ARGS -u TELEOP_OUT -u TELEOP_UID "
        "-u TELEOP_GID " +
        shell_quote(bin_) + " -f " + shell_quote(file.string()) + " --project-directory " +
        shell_quote(kDeploy.string()) + " config");
  }
  std::string bin_;
};

TEST_F(DockerCompose, ConfigAcceptsTheComposeFile) {
  const CommandResult r = config(kDeploy / "docker-compose.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* service : {"teleop-leader:", "teleop-channel:", "teleop-follower:"})
    EXPECT_NE(r.output.find(std::string("  ") + service), std::string::npos) << service;
  // One program per service, with the command line of the programs (issue 3).
  for (const char* role : {"leader", "channel", "follower"}) {
    const std::regex cmd(std::string("exec teleop-") + role +
                         " --config \\S+ --domain \\S+ --pair\\s+0 [^\\n]*");
    EXPECT_TRUE(std::regex_search(r.output, cmd)) << role << "\n" << r.output;
  }
  EXPECT_NE(r.output.find("--out out"), std::string::npos);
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

TEST_F(DockerCompose, StaticAddressesAreTheCycloneDdsPeers) {
  const CommandResult r = config(kDeploy / "docker-compose.yml");
  ASSERT_EQ(r.code, 0) << r.output;
  const std::set<std::string> addresses =
      all(r.output, std::regex("ipv4_address: (\\d+\\.\\d+\\.\\d+\\.\\d+)"));
  EXPECT_EQ(addresses.size(), 3u) << r.output;
  for (const std::string& a : addresses) EXPECT_EQ(a.rfind("172.28.0.", 0), 0u) << a;
  const std::string xml = read(kDeploy / "docker" / "cyclonedds.xml");
  EXPECT_EQ(all(xml, std::regex("<Peer address=\"([^\"]+)\"")), addresses) << xml;
  EXPECT_NE(xml.find("<NetworkInterface name=\"eth0\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << xml;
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

TEST(DockerFiles, DockerfileBuildsOnBookwormWithTheProjectsPackages) {
  const std::string df = read(kDeploy / "docker" / "Dockerfile");
  EXPECT_NE(df.find("FROM debian:bookworm"), std::string::npos);
  // Every package of scripts/lib.sh's TELEOP_PACKAGES but docker-compose.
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
    if (p == "docker-compose") continue;
    EXPECT_NE(df.find(" " + p), std::string::npos) << p << " is not installed in the image";
    ++n;
  }
  EXPECT_GE(n, 10);
  EXPECT_NE(df.find("-B /opt/teleop/build"), std::string::npos);
  EXPECT_NE(df.find("/opt/teleop/bin"), std::string::npos);
}

}  // namespace
