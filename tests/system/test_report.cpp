// `teleop report`: end to end on a short `teleop sim` run, and its input errors.
// The suite is named teleop_report so that `ctest -R report` selects it.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "test_support.hpp"

namespace {

namespace fs = std::filesystem;

using teleop::testing::CommandResult;
using teleop::testing::shell_quote;

CommandResult run(const std::string& args) { return teleop::testing::run_teleop(args); }

bool gnuplot_on_path() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

class teleop_report : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "teleop_report_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string dir_arg() const { return shell_quote(dir_.string()); }

  fs::path dir_;
};

TEST_F(teleop_report, DrawsThreePngsFromASimRun) {
  if (!gnuplot_on_path()) GTEST_SKIP() << "gnuplot is not on PATH (install gnuplot-nox)";
  const CommandResult sim =
      run("sim " + shell_quote(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json") +
          " --duration 2 --controller pd_d,afpd_d --quiet --out " + dir_arg());
  ASSERT_EQ(sim.code, 0) << sim.output;

  const CommandResult rep = run("report " + dir_arg());
  ASSERT_EQ(rep.code, 0) << rep.output;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "report.gp")) << "the script is kept for users";
  for (const char* name : {"fig4_joints.png", "fig5_tracking_error.png", "fig6_energy.png"}) {
    SCOPED_TRACE(name);
    const fs::path png = dir_ / name;
    ASSERT_TRUE(fs::is_regular_file(png));
    EXPECT_GT(fs::file_size(png), 8u * 1024u) << "too small to hold two drawn panels";
    std::ifstream in(png, std::ios::binary);
    std::array<char, 8> sig{};
    in.read(sig.data(), sig.size());
    EXPECT_EQ(std::string(sig.data(), sig.size()), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_NE(rep.output.find(png.string()), std::string::npos)
        << "the list of files written names it:\n"
        << rep.output;
  }
}

TEST_F(teleop_report, EmptyDirectoryIsUsageErrorNamingSummary) {
  const CommandResult rep = run("report " + dir_arg());
  EXPECT_EQ(rep.code, 2) << rep.output;
  EXPECT_NE(rep.output.find("summary.json"), std::string::npos) << rep.output;
}

TEST_F(teleop_report, MissingDirectoryIsUsageError) {
  const CommandResult rep = run("report " + shell_quote((dir_ / "nowhere").string()));
  EXPECT_EQ(rep.code, 2) << rep.output;
  EXPECT_NE(rep.output.find("nowhere"), std::string::npos) << rep.output;
}

TEST_F(teleop_report, ControllerWithoutCsvIsUsageErrorNamingIt) {
  write_file(dir_ / "summary.json", R"({"scenario": "t", "controllers": {"pd_d": {}}})");
  const CommandResult rep = run("report " + dir_arg());
  EXPECT_EQ(rep.code, 2) << rep.output;
  EXPECT_NE(rep.output.find("pd_d.csv"), std::string::npos) << rep.output;
}

TEST_F(teleop_report, CsvWithoutExpectedColumnsIsUsageErrorNamingIt) {
  write_file(dir_ / "summary.json", R"({"scenario": "t", "controllers": {"afpd_d": {}}})");
  write_file(dir_ / "afpd_d.csv", "t,ql_1,ql_2,qf_1\n0,1,2,3\n");
  const CommandResult rep = run("report " + dir_arg());
  EXPECT_EQ(rep.code, 2) << rep.output;
  EXPECT_NE(rep.output.find("afpd_d.csv"), std::string::npos) << rep.output;
  EXPECT_NE(rep.output.find("qf_2"), std::string::npos) << rep.output;
  EXPECT_NE(rep.output.find("e_leader"), std::string::npos) << rep.output;
}

TEST_F(teleop_report, MissingGnuplotExits1AndSaysWhatToInstall) {
  write_file(dir_ / "summary.json", R"({"scenario": "t", "controllers": {"pd_d": {}}})");
  write_file(dir_ / "pd_d.csv",
             "t,ql_1,qf_1,e_follower,e_leader\n0,0.1,0.2,0,0\n0.001,0.1,0.2,0,0\n");
  const CommandResult rep =
      run("report " + dir_arg() + " --gnuplot " + shell_quote((dir_ / "no-such-gnuplot").string()));
  EXPECT_EQ(rep.code, 1) << rep.output;
  EXPECT_NE(rep.output.find("gnuplot-nox"), std::string::npos) << rep.output;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "report.gp")) << "the script is written regardless";
}

}  // namespace
