// The checks of a URDF document before urdfdom and kdl_parser read it (docs/models.md §8,
// "Checked when read"; common/src/model/urdf_check.cpp, issue 22 item 5):
//  - a URDF that is not a tree (a link with two parent joints, a loop of joints detached
//    from the root, a joint from a link to itself, two roots, a joint naming no link) is
//    refused naming the element; through `teleop check` with exit 2 (kdl_parser recursed
//    without end on a closed loop: SIGSEGV, or the chain walk never ended);
//  - the chain's inertials as written: a mass of 1e300 or nan, an inertia of nan or beyond
//    the bound, a centre of mass 1e300 m away, a chain with no <inertial>, a moving joint
//    that moves no mass;
//  - the size: a 60 MB document refused by its size before it is read (the RSS of
//    `teleop check` stays small), more than kMaxUrdfLinks links refused.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "process_support.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/model/urdf_check.hpp"
#include "teleop/util/file_input.hpp"
#include "test_support.hpp"
#include "urdf_support.hpp"

namespace {

using teleop::model::KdlChain;
using teleop::model::UrdfError;
using teleop::model::UrdfParams;
using teleop::testing::shell_quote;

std::string panda_file() {
  return std::string(TELEOP_SOURCE_DIR) + "/config/robots/panda_cutting.urdf";
}

std::string panda_text() {
  return teleop::util::read_regular_file(panda_file(), "URDF", teleop::util::kMaxConfigFileBytes);
}

/// The Panda's URDF with `from` replaced by `to` (once; `from` must occur), to a file.
std::string edited_panda_file(const std::string& stem, const std::string& from,
                              const std::string& to) {
  std::string t = panda_text();
  const size_t at = t.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) t.replace(at, from.size(), to);
  return teleop::testing::write_temp_file(stem, t);
}

UrdfParams panda(const std::string& file) {
  UrdfParams u;
  u.file = file;
  u.base_link = "panda_link0";
  u.tool_link = "cutting_head";
  return u;
}

struct Refusal {
  std::string element;
  std::string what;
};

/// The UrdfError of building the Panda's chain from `file` (empty if it was built).
Refusal refusal(const std::string& file) {
  try {
    KdlChain k(panda(file));
  } catch (const UrdfError& e) {
    return {e.element(), e.what()};
  }
  return {};
}

/// Building the Panda's chain from `file` is refused at `element` (if not empty) with `phrase`
/// in the message.
void expect_refused(const std::string& file, const std::string& element,
                    const std::string& phrase) {
  SCOPED_TRACE(file);
  const Refusal r = refusal(file);
  if (!element.empty()) {
    EXPECT_EQ(r.element, element) << r.what;
  }
  EXPECT_NE(r.what.find(phrase), std::string::npos) << r.what;
}

/// A joint before </robot>.
std::string with_joint(const std::string& stem, const std::string& name, const std::string& type,
                       const std::string& parent, const std::string& child,
                       const std::string& extra_links = "") {
  return edited_panda_file(stem, "</robot>",
                           extra_links + "  <joint name=\"" + name + "\" type=\"" + type +
                               "\">\n    <parent link=\"" + parent + "\"/>\n    <child link=\"" +
                               child + "\"/>\n  </joint>\n</robot>");
}

const std::string kLoop = "closed kinematic loops cannot be modelled";

// ---- not a tree ---------------------------------------------------------------------------

// A second joint into panda_link3 closes the loop link3 → 4 → 5 → 3. Named "a_loop" urdfdom
// keeps joint3 as link3's parent and kdl_parser recursed 3 → 4 → 5 → 3 … (SIGSEGV); named
// "z_loop" the chain walk from the tool went round the loop for ever.
TEST(UrdfCheck, LinkWithTwoParentJointsRefused) {
  for (const char* name : {"a_loop", "z_loop"}) {
    const Refusal r = refusal(
        with_joint(std::string(name) + ".urdf", name, "fixed", "panda_link5", "panda_link3"));
    EXPECT_EQ(r.element, "link \"panda_link3\"") << r.what;
    EXPECT_NE(r.what.find("is the child of two joints"), std::string::npos) << r.what;
    EXPECT_NE(r.what.find(name), std::string::npos) << r.what;
    EXPECT_NE(r.what.find(kLoop), std::string::npos) << r.what;
  }
}

// Two links joined to each other both ways: each has one parent, the root is still unique,
// urdfdom accepts it; the loop is found and its joints named parent to child.
TEST(UrdfCheck, DetachedLoopRefused) {
  const std::string links =
      "  <link name=\"x\"/>\n  <link name=\"y\"/>\n"
      "  <joint name=\"x_to_y\" type=\"fixed\">\n    <parent link=\"x\"/>\n"
      "    <child link=\"y\"/>\n  </joint>\n";
  const Refusal r = refusal(with_joint("detached.urdf", "y_to_x", "fixed", "y", "x", links));
  EXPECT_NE(r.what.find("closes a loop"), std::string::npos) << r.what;
  EXPECT_TRUE(r.element == "joint \"x_to_y\"" || r.element == "joint \"y_to_x\"") << r.element;
  EXPECT_NE(r.what.find("\"x_to_y\""), std::string::npos) << r.what;
  EXPECT_NE(r.what.find("\"y_to_x\""), std::string::npos) << r.what;
}

TEST(UrdfCheck, OtherMalformedTreesRefused) {
  expect_refused(with_joint("self.urdf", "self", "fixed", "panda_link8", "panda_link8"),
                 "joint \"self\"", "to itself");
  expect_refused(with_joint("nolink.urdf", "dangling", "fixed", "panda_link8", "no_such_link"),
                 "joint \"dangling\"", "<child link=\"no_such_link\"> names no <link>");
  const std::string two_roots =
      edited_panda_file("tworoots.urdf", "</robot>", "<link name=\"island\"/></robot>");
  expect_refused(two_roots, "file \"" + two_roots + "\"", "more than one root link");
  expect_refused(
      edited_panda_file("twice.urdf", "</robot>", "<link name=\"panda_link2\"/></robot>"),
      "link \"panda_link2\"", "defined twice");
  expect_refused(edited_panda_file("notrobot.urdf", "<robot name=\"panda_cutting\">", "<robo>"), "",
                 "not a valid URDF");
}

// Elements nested deeper than the XML reader's bound are refused by the check (urdfdom's
// TinyXML reads nesting recursively, without a bound).
TEST(UrdfCheck, DeepNestingRefused) {
  std::string deep;
  for (int i = 0; i < 200000; ++i) deep += "<a>";
  for (int i = 0; i < 200000; ++i) deep += "</a>";
  expect_refused(
      edited_panda_file("deep.urdf", "</robot>", "<gazebo>" + deep + "</gazebo></robot>"), "",
      "not a valid URDF");
}

// A closed loop through `teleop check`: exit 2 at the scenario key, not a crash or a hang.
TEST(UrdfCheck, ClosedLoopExitsTwoThroughTeleopCheck) {
  const std::string experiment = std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json";
  for (const char* name : {"a_loop", "z_loop"}) {
    const std::string file =
        with_joint(std::string(name) + "_cli.urdf", name, "fixed", "panda_link5", "panda_link3");
    const auto r = teleop::testing::run_command(
        "timeout 120 " + shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " check " +
        shell_quote(experiment) + " --set " + shell_quote("follower.robot.file=\"" + file + "\""));
    EXPECT_EQ(r.code, 2) << name << ": " << r.output;
    EXPECT_NE(r.output.find("follower.robot.file"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("link \"panda_link3\""), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(kLoop), std::string::npos) << r.output;
  }
}

// A joint name the device boundary cannot carry (over 63 bytes, docs/devices.md "Types"):
// exit 2 from `teleop check` at the file's key, naming the joint; 63 bytes are read.
TEST(UrdfCheck, JointNameOverTheBoundaryBoundRefused) {
  const std::string experiment = std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json";
  for (const std::size_t len : {std::size_t{63}, std::size_t{64}}) {
    const std::string name(len, 'j');
    const std::string file =
        edited_panda_file("name" + std::to_string(len) + ".urdf", "<joint name=\"panda_joint4\"",
                          "<joint name=\"" + name + "\"");
    const auto r = teleop::testing::run_command(
        "timeout 120 " + shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop") + " check " +
        shell_quote(experiment) + " --set " + shell_quote("follower.robot.file=\"" + file + "\""));
    if (len == 63) {  // read (`teleop check` then reports the conditions: exit 0 or 1)
      EXPECT_NE(r.code, 2) << r.output;
      EXPECT_EQ(r.output.find("follower.robot.file"), std::string::npos) << r.output;
      continue;
    }
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("follower.robot.file"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("joint \"" + name + "\""), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("at most 63 bytes"), std::string::npos) << r.output;
  }
}

// ---- the chain's inertials --------------------------------------------------------------

const std::string kLink3Mass = "<mass value=\"3.228604\"/>";

const std::string kLink3 = "link \"panda_link3\"", kLink1 = "link \"panda_link1\"";
const std::string kLink1Com = "<origin xyz=\"3.875e-03 2.081e-03 0\"";

TEST(UrdfCheck, MassOutsideItsRangeRefused) {
  expect_refused(edited_panda_file("m1e300.urdf", kLink3Mass, "<mass value=\"1e300\"/>"), kLink3,
                 "<inertial><mass value> must be in (0, 10000] kg, got 1e+300");
  expect_refused(edited_panda_file("m0.urdf", kLink3Mass, "<mass value=\"0\"/>"), kLink3,
                 "must be in (0, 10000] kg, got 0");
  // The bound itself is a mass.
  EXPECT_EQ(refusal(edited_panda_file("m1e4.urdf", kLink3Mass, "<mass value=\"10000\"/>")).what,
            "");
}

// urdfdom reads an <inertial> it cannot parse as mass 0 ("got 0"); the check reports the text.
TEST(UrdfCheck, NanAndNonNumbersReportedAsWritten) {
  for (const char* bad : {"nan", "NaN", "inf", "1e400", "3.2kg"}) {
    const std::string file =
        edited_panda_file("mnan.urdf", kLink3Mass, std::string("<mass value=\"") + bad + "\"/>");
    expect_refused(
        file, kLink3,
        std::string("<inertial><mass value> must be a finite number, got \"") + bad + "\"");
    EXPECT_EQ(refusal(file).what.find("got 0"), std::string::npos);
  }
  expect_refused(edited_panda_file("inan.urdf", "izz=\"1.0830e-02\"", "izz=\"nan\""), kLink3,
                 "<inertial><inertia izz> must be a finite number, got \"nan\"");
  expect_refused(edited_panda_file("onan.urdf", kLink1Com, "<origin xyz=\"nan 2.081e-03 0\""),
                 kLink1, "<inertial><origin xyz> must be three finite numbers, got \"nan");
  // A leading '+' and blanks are numbers for urdfdom too.
  EXPECT_EQ(
      refusal(edited_panda_file("plus.urdf", kLink3Mass, "<mass value=\" +3.228604 \"/>")).what,
      "");
}

TEST(UrdfCheck, InertiaAndCentreOfMassOutsideTheirRangesRefused) {
  expect_refused(
      edited_panda_file("ibig.urdf",
                        "ixx=\"1.9640e-03\" ixy=\"1.0900e-04\" ixz=\"-1.1580e-03\" "
                        "iyy=\"4.3540e-03\" iyz=\"3.4100e-04\" izz=\"5.4330e-03\"",
                        "ixx=\"2e4\" ixy=\"0\" ixz=\"0\" iyy=\"2e4\" iyz=\"0\" izz=\"2e4\""),
      "link \"panda_link6\"", "principal moments at most 10000 kg·m², got principal moments 20000");
  expect_refused(edited_panda_file("ofar.urdf", kLink1Com, "<origin xyz=\"1e300 2.081e-03 0\""),
                 kLink1, "centre of mass must be within 100 m");
}

/// The Panda's URDF without the <inertial> of `link` (or, with "", without any).
std::string panda_without_inertial(const std::string& stem, const std::string& link) {
  std::string t = panda_text();
  size_t from = link.empty() ? 0 : t.find("<link name=\"" + link + "\">");
  EXPECT_NE(from, std::string::npos);
  for (size_t a; (a = t.find("<inertial>", from)) != std::string::npos;) {
    t.erase(a, t.find("</inertial>", a) + std::string("</inertial>").size() - a);
    if (!link.empty()) break;
  }
  return teleop::testing::write_temp_file(stem, t);
}

// Every <inertial> removed: the arm has no mass (the simulation diverged before).
TEST(UrdfCheck, ChainWithoutInertialRefused) {
  const std::string file = panda_without_inertial("massless.urdf", "");
  ASSERT_EQ(teleop::testing::read_file(file).find("<mass"), std::string::npos);
  expect_refused(file, "link \"cutting_head\"",
                 "no link of the chain from link \"panda_link0\" to it has an <inertial>");
}

// Link 7 without its <inertial>: joint 7 moves only massless links (link 7, the flange and
// the cutting head); its row of M(q) would be zero.
TEST(UrdfCheck, JointThatMovesNoMassRefused) {
  expect_refused(panda_without_inertial("light7.urdf", "panda_link7"), "joint \"panda_joint7\"",
                 "moves no mass");
}

// ---- the size ---------------------------------------------------------------------------

/// A chain l0 → l1 … → ln: revolute joints and links with an <inertial>, or (`bare`) fixed
/// joints and bare links, about 100 bytes a link.
std::string long_chain(int n, bool bare = false) {
  const std::string inertial =
      "<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" "
      "iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>";
  const std::string moving =
      "<axis xyz=\"0 0 1\"/><limit effort=\"1\" velocity=\"1\" "
      "lower=\"-1\" upper=\"1\"/>";
  std::string u = "<robot name=\"long\">\n<link name=\"l0\"/>\n";
  for (int i = 1; i <= n; ++i) {
    const std::string l = "l" + std::to_string(i), p = "l" + std::to_string(i - 1);
    u += "<link name=\"" + l + "\">" + (bare ? "" : inertial) + "</link>\n<joint name=\"j" +
         std::to_string(i) + "\" type=\"" + (bare ? "fixed" : "revolute") + "\"><parent link=\"" +
         p + "\"/><child link=\"" + l + "\"/>" + (bare ? "" : moving) + "</joint>\n";
  }
  return u + "</robot>\n";
}

TEST(UrdfCheck, MoreLinksThanTheBoundRefused) {
  const std::string text = long_chain(teleop::model::kMaxUrdfLinks + 1);
  ASSERT_LT(text.size(), teleop::model::kMaxUrdfBytes);
  UrdfParams u;
  u.file = teleop::testing::write_temp_file("many.urdf", text);
  u.base_link = "l0";
  u.tool_link = "l5";
  try {
    KdlChain k(u);
    ADD_FAILURE() << "built a chain from " << teleop::model::kMaxUrdfLinks + 1 << " links";
  } catch (const UrdfError& e) {
    EXPECT_EQ(e.element(), "file \"" + u.file + "\"");
    EXPECT_NE(std::string(e.what()).find("more than 1024 <link> elements"), std::string::npos)
        << e.what();
  }
  // At the bound: read.
  u.file =
      teleop::testing::write_temp_file("bound.urdf", long_chain(teleop::model::kMaxUrdfLinks - 1));
  EXPECT_NO_THROW(KdlChain k(u));
}

/// Runs `teleop check CONFIG --set SET` and returns its exit code and peak RSS (KiB).
std::pair<int, long> check_with_rss(const std::string& config, const std::string& set,
                                    const std::string& log) {
  teleop::testing::Process p(
      {std::string(TELEOP_BIN_DIR) + "/teleop", "check", config, "--set", set}, log);
  const int code = p.wait(300.0);
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);  // the largest of the waited-for children: this one
  return {code, ru.ru_maxrss};
}

// The document: 480 000 links (50 MB here, 60 MB in the issue). Refused by its size before
// it is read; on main `teleop check` took 1.2 GB building the model before the 32-joint bound
// refused it.
TEST(UrdfCheck, OversizeFileRefusedBeforeItCostsMemory) {
  teleop::testing::TempDir dir;
  const std::string file = (dir.path() / "huge.urdf").string();
  {
    std::ofstream out(file);
    out << long_chain(480000, /*bare=*/true);
  }
  ASSERT_GT(std::filesystem::file_size(file), std::size_t{45} << 20);
  const std::string log = (dir.path() / "check.log").string();
  const std::string panda = std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json";
  // The same program on the experiment's own URDF first: the peak RSS to hold the refusal
  // against (a sanitizer's shadow memory alone is some 300 MB). getrusage reports the largest
  // child waited for, so the second figure is at least the first.
  // (It exits 1: Theorem 1 fails for the experiment's gains, docs/control.md.)
  const auto [base_code, base_kib] = check_with_rss(panda, "duration=1", log);
  ASSERT_TRUE(base_code == 0 || base_code == 1) << teleop::testing::read_file(log);
  const auto [code, rss_kib] = check_with_rss(panda, "follower.robot.file=\"" + file + "\"", log);
  const std::string out = teleop::testing::read_file(log);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("follower.robot.file"), std::string::npos) << out;
  EXPECT_NE(out.find("the URDF file is larger than 4 MiB"), std::string::npos) << out;
  EXPECT_LT(rss_kib, base_kib + 64L * 1024)
      << "peak RSS of teleop check (KiB), against " << base_kib << " KiB on the Panda's URDF";
}

}  // namespace
