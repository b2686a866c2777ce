// Recordings as the input of `teleop merge` and `teleop report`, and the recorder's bad paths
// (docs/recording.md): a short real run recorded by `teleop record` beside its CSV logs; the
// merge of the recording equals the merge of the CSVs (rows and metrics, to the CSVs' 10
// digits), report draws the same figures from either, a truncated or corrupt recording is
// exit 2 naming the byte offset, and a recording path that is a directory, unwritable or on a
// full disk ends the recorder with a message naming it; a view port in use, exit 2 naming it.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "process_support.hpp"
#include "teleop/io/run_logs.hpp"
#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;
using teleop::testing::run_command;
using teleop::testing::run_teleop;
using teleop::testing::shell_quote;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";
const std::string kTeleop = shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop");

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

std::string env() {
  return "CYCLONEDDS_URI=" +
         shell_quote(std::string("file://") + TELEOP_SOURCE_DIR + "/config/dds/loopback.xml") + " ";
}

// One recorded run for all cases: DIR/run (teleop run's files), DIR/rec.mcap, and, when a
// 64 KiB tmpfs can be mounted, DIR/full/rec.mcap from a second recorder on that full disk.
class McapInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new teleop::testing::TempDir;
    const fs::path d = dir_->path();
    fs::create_directories(d / "full");
    full_ = mount("tmpfs", (d / "full").c_str(), "tmpfs", 0, "size=64k") == 0;
    const int domain = 200 + static_cast<int>(getpid()) % 31;
    const std::string rec = kTeleop + " record --domain " + std::to_string(domain) + " --out ";
    const std::string script =
        rec + shell_quote((d / "rec.mcap").string()) + " 2>" +
        shell_quote((d / "rec.log").string()) + " & r=$!; " +
        (full_ ? rec + shell_quote((d / "full/rec.mcap").string()) + " --chunk-ms 50 2>" +
                     shell_quote((d / "full.log").string()) + " & f=$!; "
               : std::string("f=; ")) +
        "sleep 1; " + kTeleop + " run " + shell_quote(kPaper) + " --duration 2 --quiet --domain " +
        std::to_string(domain) + " --out " + shell_quote((d / "run").string()) +
        "; echo run=$?; kill -INT $r $f; wait $r; echo rec=$?; [ -z \"$f\" ] || { wait $f; "
        "echo full=$?; }";
    setup_ =
        new teleop::testing::CommandResult(run_command(env() + "sh -c " + shell_quote(script)));
  }
  static void TearDownTestSuite() {
    if (full_) umount((dir_->path() / "full").c_str());
    delete setup_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_NE(setup_->output.find("run=0"), std::string::npos) << setup_->output;
    ASSERT_NE(setup_->output.find("rec=0"), std::string::npos)
        << setup_->output << teleop::testing::read_file((d() / "rec.log").string());
  }
  static fs::path d() { return dir_->path(); }
  static std::string q(const fs::path& p) { return shell_quote(p.string()); }
  static std::string config() { return " --config " + q(d() / "run/scenario.json"); }

  static teleop::testing::TempDir* dir_;
  static teleop::testing::CommandResult* setup_;
  static bool full_;
};
teleop::testing::TempDir* McapInput::dir_ = nullptr;
teleop::testing::CommandResult* McapInput::setup_ = nullptr;
bool McapInput::full_ = false;

bool close(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return std::fabs(a - b) <= 2e-9 * std::max(std::fabs(a), std::fabs(b)) + 1e-12;
}

TEST_F(McapInput, MergeOfTheRecordingIsTheMergeOfTheCsvLogs) {
  const auto r = run_teleop("merge " + q(d() / "rec.mcap") + config() + " --out " + q(d() / "mc"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string type = read_json(d() / "run/scenario.json")["controller"]["type"];
  const auto csv = teleop::io::read_csv_table((d() / "run" / (type + ".csv")).string());
  const auto rec = teleop::io::read_csv_table((d() / "mc" / (type + ".csv")).string());
  ASSERT_EQ(csv.header, rec.header);
  EXPECT_EQ(rec.rows(), csv.rows()) << "the recorder missed ticks:\n" << r.output;
  std::size_t compared = 0;
  for (std::size_t i = 0, j = 0; i < csv.rows() && j < rec.rows();) {
    const double tc = csv.row(i)[0], tr = rec.row(j)[0];
    if (!close(tc, tr)) {
      (tc < tr ? i : j)++;
      continue;
    }
    for (std::size_t c = 1; c < csv.columns(); ++c) {
      if (csv.header[c].rfind("xi", 0) == 0) {  // the controllers' states: not on the wire
        EXPECT_TRUE(std::isnan(rec.row(j)[c]));
        continue;
      }
      ASSERT_TRUE(close(csv.row(i)[c], rec.row(j)[c]))
          << csv.header[c] << " at t = " << tc << ": " << csv.row(i)[c] << " vs " << rec.row(j)[c];
    }
    ++compared, ++i, ++j;
  }
  EXPECT_GT(compared, csv.rows() * 99 / 100);
  const nlohmann::json a = read_json(d() / "run/summary.json")["controllers"][type];
  const nlohmann::json b = read_json(d() / "mc/summary.json")["controllers"][type];
  int metrics = 0;
  for (const auto& [k, v] : a.items()) {
    if (!v.is_number() || k == "wall_time_s") continue;
    ASSERT_TRUE(b.contains(k)) << k;
    // Metrics over 2000 rows of 10-digit numbers (the CSV) against the exact doubles.
    EXPECT_NEAR(v.get<double>(), b[k].get<double>(), 1e-7 * std::fabs(v.get<double>()) + 1e-10)
        << k;
    ++metrics;
  }
  EXPECT_GE(metrics, 5) << a.dump(1);
  EXPECT_EQ(read_json(d() / "mc/summary.json")["runtime"]["source"], "recording");
}

TEST_F(McapInput, ReportDrawsTheSameFiguresFromTheRecording) {
  if (run_command("command -v gnuplot").code != 0) GTEST_SKIP() << "gnuplot not installed";
  const auto a = run_teleop("report " + q(d() / "run"));
  ASSERT_EQ(a.code, 0) << a.output;
  const auto b = run_teleop("report " + q(d() / "rec.mcap") + config() + " --out " + q(d() / "rp"));
  ASSERT_EQ(b.code, 0) << b.output;
  int pngs = 0;
  for (const auto& e : fs::directory_iterator(d() / "run")) {
    if (e.path().extension() != ".png") continue;
    EXPECT_TRUE(fs::exists(d() / "rp" / e.path().filename())) << e.path().filename();
    EXPECT_GT(fs::file_size(d() / "rp" / e.path().filename()), 1000u);
    ++pngs;
  }
  EXPECT_GE(pngs, 2);
}

TEST_F(McapInput, TruncatedOrCorruptRecordingIsExit2NamingTheOffset) {
  std::ifstream in(d() / "rec.mcap", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 4096u);
  const auto write = [&](const char* name, const std::string& b) {
    std::ofstream(d() / name, std::ios::binary) << b;
    return q(d() / name);
  };
  const std::string cut = write("cut.mcap", bytes.substr(0, bytes.size() / 2));
  std::string spoilt = bytes;
  spoilt[bytes.size() / 3] = static_cast<char>(spoilt[bytes.size() / 3] ^ 0x5A);
  const std::string bad = write("bad.mcap", spoilt);
  for (const std::string& file : {cut, bad})
    for (const char* cmd : {"merge ", "report "}) {
      const auto r = run_teleop(cmd + file + config() + " --out " + q(d() / "x"));
      EXPECT_EQ(r.code, 2) << cmd << file << "\n" << r.output;
      EXPECT_NE(r.output.find(": offset "), std::string::npos) << r.output;
      EXPECT_NE(r.output.find("expected "), std::string::npos) << r.output;
      EXPECT_FALSE(fs::exists(d() / "x/summary.json")) << r.output;
    }
  // The cut file: what is readable, and what was lost after the last complete chunk.
  const auto c = run_teleop("record --check " + cut);
  EXPECT_EQ(c.code, 2) << c.output;
  EXPECT_NE(c.output.find("readable up to offset "), std::string::npos) << c.output;
  EXPECT_NE(c.output.find(" bytes after it are lost"), std::string::npos) << c.output;
}

TEST(RecordPaths, ThatCannotBeWrittenAreExit2NamingThePath) {
  teleop::testing::TempDir dir;
  const fs::path d = dir.path();
  const std::string domain = std::to_string(200 + (static_cast<int>(getpid()) + 7) % 31);
  const bool root = geteuid() == 0;
  fs::create_directories(d / "ro");
  fs::permissions(d / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  // Root writes into any folder: /sys refuses new files to everyone.
  const std::string unwritable = root ? "/sys/teleop-test.mcap" : (d / "ro/r.mcap").string();
  for (const std::string& out : {d.string(), unwritable, std::string("/dev/full")}) {
    const auto r = run_command(env() + kTeleop + " record --domain " + domain +
                               " --duration 1 --out " + shell_quote(out));
    EXPECT_EQ(r.code, 2) << out << "\n" << r.output;
    EXPECT_NE(r.output.find("--out " + out + ": "), std::string::npos) << r.output;
  }
  const auto dev_full =
      run_command(env() + kTeleop + " record --domain " + domain + " --duration 1 --out /dev/full");
  EXPECT_NE(dev_full.output.find("No space left on device"), std::string::npos) << dev_full.output;
}

// `teleop view` on a port another socket listens on, and on an address that is none: exit 2
// naming the address and port (view_clients.sh checks the first with node; this without).
TEST(ViewPort, InUseOrNoAddressIsExit2NamingIt) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  ASSERT_EQ(::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const std::string port = std::to_string(ntohs(a.sin_port));
  const std::string view = env() + kTeleop + " view --domain " +
                           std::to_string(200 + (static_cast<int>(getpid()) + 9) % 31) +
                           " --duration 1 ";
  const auto in_use = run_command(view + "--port " + port);
  ::close(fd);
  EXPECT_EQ(in_use.code, 2) << in_use.output;
  EXPECT_NE(in_use.output.find("--bind/--port 127.0.0.1:" + port + ": Address already in use"),
            std::string::npos)
      << in_use.output;
  const auto bad = run_command(view + "--bind not-an-address");
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("not-an-address is not an IP address"), std::string::npos)
      << bad.output;
}

TEST_F(McapInput, FullDiskStopsTheRecordingAndSaysWhatWasLost) {
  if (!full_) GTEST_SKIP() << "cannot mount a tmpfs here (needs CAP_SYS_ADMIN)";
  const std::string log = teleop::testing::read_file((d() / "full.log").string());
  EXPECT_NE(setup_->output.find("full=1"), std::string::npos) << setup_->output << log;
  EXPECT_NE(log.find((d() / "full/rec.mcap").string() + ": write failed: No space left on device"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("the file is readable up to its last chunk"), std::string::npos) << log;
  EXPECT_NE(log.find("received samples lost"), std::string::npos) << log;
  const auto c = run_teleop("record --check " + q(d() / "full/rec.mcap"));
  EXPECT_EQ(c.code, 2) << c.output;
  // Every message the recorder says it wrote is readable, up to the bytes it says it wrote.
  const std::regex wrote(": (\\d+) messages in (\\d+) chunks, (\\d+) bytes;");
  std::smatch w;
  ASSERT_TRUE(std::regex_search(log, w, wrote)) << log;
  EXPECT_NE(c.output.find("readable up to offset " + w[3].str() + " (" + w[1].str() +
                          " messages in " + w[2].str() + " chunks)"),
            std::string::npos)
      << c.output << log;
}

}  // namespace
