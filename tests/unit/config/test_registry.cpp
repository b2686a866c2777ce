// The registry of controller and delay types (teleop/config/registry.hpp): names, the
// linking route (types registered by the test itself, used through a scenario), and
// plugins loaded by path, good and bad (tests/support/registry_test_plugin.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "teleop/config/limits.hpp"
#include "teleop/config/registry.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/util/error.hpp"

namespace {

using teleop::config::ConfigError;
using teleop::config::ControllerEntry;
using teleop::config::DelayEntry;
using teleop::config::Registry;

const std::string kPaper = std::string(TELEOP_SOURCE_DIR) + "/config/paper.json";

std::string config_error(const std::vector<std::string>& sets) {
  try {
    teleop::config::load_scenario(kPaper, sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

// A constant delay under another name, with a required key: the linking route.
class FixedDelay final : public teleop::delay::DelayProfile {
 public:
  explicit FixedDelay(double d) : d_(d) {}
  double delay(double) const noexcept override { return d_; }
  double rate(double) const noexcept override { return 0.0; }
  double upper_bound() const noexcept override { return d_; }
  std::string describe() const override { return "fixed " + std::to_string(d_); }
  std::unique_ptr<DelayProfile> clone() const override { return std::make_unique<FixedDelay>(d_); }

 private:
  double d_;
};

// Registers, once per process, "test_pd" (the built-in pd_d under another name, with a
// parameters object {"scale": k} multiplying kd) and the delay type "fixed" {"d": s}.
void register_test_types() {
  static bool done = false;
  if (done) return;
  done = true;
  ControllerEntry c;
  c.name = "test_pd";
  c.configure = [](const teleop::config::JsonObject& p,
                   const teleop::control::ControllerParams& common) {
    teleop::control::ControllerParams q = common;
    q.type = teleop::control::ControllerType::kPdD;
    q.kd *= p.number_or("scale", 1.0, teleop::config::above(0.0, 100.0));
    return teleop::config::ControllerMaker(
        [q](teleop::control::Role role, int dof) -> std::unique_ptr<teleop::control::Controller> {
          return teleop::control::make_controller(role, dof, q);
        });
  };
  c.theorem1_bound = [](const teleop::control::ControllerParams& p, double mu) {
    return teleop::control::theorem1_bound(teleop::control::ControllerType::kPdD, p, mu);
  };
  Registry::global().add_controller(c);
  DelayEntry d;
  d.name = "fixed";
  d.configure = [](const teleop::config::JsonObject& o, const teleop::config::DelayContext&) {
    const double v = o.number("d", teleop::config::in(0.0, teleop::config::limits::kMaxDelay));
    return teleop::config::DelayMaker([v]() -> std::unique_ptr<teleop::delay::DelayProfile> {
      return std::make_unique<FixedDelay>(v);
    });
  };
  Registry::global().add_delay(d);
}

TEST(Registry, BuiltinsAndNames) {
  Registry r;
  const std::vector<std::string> builtins{"p_d",    "pd_d", "pd_d_gamma", "pd_d_e",
                                          "afpd_d", "wave", "tdpa"};
  EXPECT_EQ(r.controller_names(), builtins);
  EXPECT_EQ(r.delay_names(), (std::vector<std::string>{"constant", "sines", "trace", "ou"}));
  EXPECT_EQ(r.delay("constant"), nullptr);  // built-in: read by the scenario parser
  ControllerEntry e = *r.controller("pd_d");
  EXPECT_THROW(r.add_controller(e), teleop::InputError);  // taken
  e.name = "has space";
  EXPECT_THROW(r.add_controller(e), teleop::InputError);
  e.name = "mine";
  e.configure = nullptr;
  EXPECT_THROW(r.add_controller(e), teleop::InputError);
  DelayEntry d;
  d.name = "sines";
  d.configure = [](const teleop::config::JsonObject&, const teleop::config::DelayContext&) {
    return teleop::config::DelayMaker();
  };
  EXPECT_THROW(r.add_delay(d), teleop::InputError);  // a built-in's name
  d.name = "mine";
  r.add_delay(d);
  EXPECT_EQ(r.delay_names().back(), "mine");
  EXPECT_EQ(Registry::quoted({"a", "b"}), "\"a\", \"b\"");
}

TEST(Registry, LinkedTypesWorkThroughTheScenario) {
  register_test_types();
  // test_pd with scale 1 is pd_d: the same numbers.
  const auto s = teleop::config::load_scenario(
      kPaper,
      {"duration=1", "controller.type=test_pd", R"(delay.forward={"type":"fixed","d":0.2})"});
  EXPECT_EQ(s.controller_type, "test_pd");
  EXPECT_EQ(s.forward.type, "fixed");
  EXPECT_EQ(teleop::config::make_delay(s.forward)->describe(), "fixed 0.200000");
  const auto a = teleop::config::make_simulation(s, "test_pd").run(false);
  const auto b = teleop::config::make_simulation(s, "pd_d").run(false);
  EXPECT_EQ(a.controller, "test_pd");
  EXPECT_EQ(a.metrics.rms_tracking_error, b.metrics.rms_tracking_error);
  EXPECT_EQ(a.forward.bound, b.forward.bound);
  EXPECT_EQ(a.forward.d_max, 0.2);
  // Its parameters object changes the law.
  const auto s2 =
      teleop::config::load_scenario(kPaper, {"duration=1", R"(controller.test_pd={"scale": 2})"});
  EXPECT_NE(teleop::config::make_simulation(s2, "test_pd").run(false).metrics.rms_tracking_error,
            b.metrics.rms_tracking_error);
}

TEST(Registry, ErrorsNameThePath) {
  register_test_types();
  EXPECT_NE(config_error({R"(controller.test_pd={"scale": -1})"})
                .find("controller.test_pd.scale: expected a number in (0, 100]"),
            std::string::npos);
  EXPECT_NE(config_error({R"(controller.test_pd={"bogus": 1})"})
                .find("controller.test_pd.bogus: unknown key"),
            std::string::npos);
  // A built-in has no parameters object of its own.
  EXPECT_NE(config_error({R"(controller.pd_d={})"}).find("controller.pd_d: unknown key"),
            std::string::npos);
  EXPECT_NE(config_error({R"(delay.forward={"type":"fixed"})"}).find("delay.forward.d: missing"),
            std::string::npos);
  EXPECT_NE(config_error({R"(delay.forward={"type":"fixed","d":0.1,"x":1})"})
                .find("delay.forward.x: unknown key"),
            std::string::npos);
  const std::string e = config_error({"controller.type=nope"});
  EXPECT_NE(e.find("controller.type: expected one of \"p_d\""), std::string::npos) << e;
  EXPECT_NE(e.find("\"test_pd\""), std::string::npos) << e;
  EXPECT_NE(config_error({"delay.backward.type=nope"}).find("\"fixed\""), std::string::npos);
}

std::string load_error(Registry& r, const std::string& path) {
  try {
    r.load_plugin(path);
  } catch (const teleop::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Plugins, LoadRegistersIntoTheGivenRegistry) {
  Registry r;
  r.load_plugin(TELEOP_TEST_PLUGIN_GOOD);
  ASSERT_NE(r.controller("plug_hold"), nullptr);
  EXPECT_EQ(Registry::global().controller("plug_hold"), nullptr);
  r.load_plugin(TELEOP_TEST_PLUGIN_GOOD);  // again: nothing happens
  const auto maker =
      r.controller("plug_hold")
          ->configure(teleop::config::JsonObject(nlohmann::json::object(), "controller.plug_hold"),
                      {});
  const auto c = maker(teleop::control::Role::kLeader, 2);
  ASSERT_NE(c, nullptr);
  EXPECT_FALSE(c->force_terms_on());
  EXPECT_FALSE(r.controller("plug_hold")->theorem1_bound);
}

TEST(Plugins, BadPluginsAreRefusedWithTheReason) {
  Registry r;
  std::string e = load_error(r, "/nonexistent/plugin.so");
  EXPECT_NE(e.find("plugin /nonexistent/plugin.so: "), std::string::npos) << e;
  e = load_error(r, TELEOP_TEST_PLUGIN_WRONG_ABI);
  EXPECT_NE(e.find("built for plugin interface 999"), std::string::npos) << e;
  EXPECT_EQ(r.controller("plug_wrong_abi"), nullptr);
  e = load_error(r, TELEOP_TEST_PLUGIN_NONE);
  EXPECT_NE(e.find("no teleop_plugin_abi/teleop_register"), std::string::npos) << e;
  e = load_error(r, TELEOP_TEST_PLUGIN_THROWS);
  EXPECT_NE(e.find("teleop_register: controller type 'p_d' is registered already"),
            std::string::npos)
      << e;
}

TEST(Plugins, NoBoundIsReportedAsSuch) {
  teleop::delay::ConstantDelay d(0.1);
  const auto c = teleop::control::check_channel(d, std::nan(""), 0.5, 100, 0.001);
  EXPECT_FALSE(c.satisfied);
  EXPECT_EQ(c.reason, "Theorem 1 gives no bound for this controller type");
}

}  // namespace
