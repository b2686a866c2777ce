// teleop-channel reads every scenario and plugin once, before any DDS participant exists
// (docs/channel.md, "Code"): a bad --pair-set is refused while DDS could not even start,
// and a plugin's type serves the pair-set scenarios after one registration.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "teleop/runtime/channel_runner.hpp"
#include "teleop/util/error.hpp"
#include "test_support.hpp"

namespace {

using teleop::testing::run_command;
using teleop::testing::shell_quote;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

// teleop-channel with a Cyclone configuration that does not exist: creating the participant
// fails (exit 3), so whatever exits 2 was refused before the participant.
teleop::testing::CommandResult channel_without_dds(const std::string& dir,
                                                   const std::string& args) {
  const std::string env = "CYCLONEDDS_URI=" + shell_quote("file://" + dir + "/no-such.xml");
  return run_command("env " + env + " " +
                     shell_quote(std::string(TELEOP_BIN_DIR) + "/teleop-channel") + " --config " +
                     shell_quote(kPaper) + " --domain 7 --out " + shell_quote(dir + "/out") +
                     " --match-timeout 1 --pair 1 --pair 2 " + args);
}

TEST(ChannelConfig, BadPairSetIsRefusedBeforeAnyParticipant) {
  teleop::testing::TempDir tmp;
  const std::string dir = tmp.path().string();
  // The control: with a good command line the participant is tried, and fails.
  auto r = channel_without_dds(dir, "--pair-set 2:delay.forward.mean=0.5");
  ASSERT_EQ(r.code, 3) << r.output;
  const std::string dds_failure = "cannot create participant";
  ASSERT_NE(r.output.find(dds_failure), std::string::npos) << r.output;
  // The pair, the scenario file and the field.
  const std::string at = "pair 2: " + kPaper + ": ";
  const struct {
    std::string args;
    std::string message;
  } bad[] = {
      {"--pair-set 2:delay.forward.mean=-1", at + "delay.forward.mean: expected a number in"},
      {"--pair-set 2:delay.nonsense=1", at + "delay.nonsense: unknown key"},
      {"--pair-set 2:delay.forward=@" TELEOP_SOURCE_DIR "/no-such-profile.json",
       "no-such-profile.json"},
      {"--pair-set 3:delay.forward.mean=0.5", "pair 3 is not relayed"},
      {"--pair-set delay.forward.mean=0.5", "expected ID:K=V"},
  };
  for (const auto& b : bad) {
    SCOPED_TRACE(b.args);
    const auto start = std::chrono::steady_clock::now();
    r = channel_without_dds(dir, b.args);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find(b.message), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find(dds_failure), std::string::npos) << r.output;
    EXPECT_LT(s, 5.0) << "a refusal does not wait for peers";
  }
}

int (*registrations_of(const char* plugin))() {
  void* h = ::dlopen(plugin, RTLD_NOW | RTLD_NOLOAD);  // the handle the registry opened
  if (h == nullptr) return nullptr;
  return reinterpret_cast<int (*)()>(::dlsym(h, "teleop_test_registrations"));
}

TEST(ChannelConfig, PluginsLoadOnceAndServeThePairSets) {
  teleop::testing::TempDir tmp;
  teleop::runtime::ProgramOptions o;
  o.config = kPaper;
  o.domain = 7;
  o.out = (tmp.path() / "out").string();
  o.pairs = {1, 2};
  o.pair_sets = {"2:controller.type=plug_count"};
  teleop::runtime::ChannelConfig c;
  // Without the plugin, pair 2's scenario names a type nobody registered: bad input (exit 2).
  {
    teleop::runtime::ProgramOptions without = o;
    EXPECT_THROW(teleop::runtime::load_channel_config(without, c), teleop::InputError);
  }
  o.plugins = {TELEOP_TEST_PLUGIN_COUNTING};
  ASSERT_NO_THROW(teleop::runtime::load_channel_config(o, c));
  ASSERT_EQ(c.pair_scenarios.size(), 2u);
  EXPECT_EQ(c.pair_scenarios[0].controller_type, c.scenario.controller_type);
  EXPECT_EQ(c.pair_scenarios[1].controller_type, "plug_count");
  int (*count)() = registrations_of(TELEOP_TEST_PLUGIN_COUNTING);
  ASSERT_NE(count, nullptr) << "the plugin is loaded";
  EXPECT_EQ(count(), 1);
}

}  // namespace
