// The control tick must not allocate (docs/conventions.md, "Real-time code"): count calls to
// the global operator new around measure → control → integrate of both endpoints, for
// every controller type, with DOF 2 (planar2), 5 (planar chain) and 7 (the Franka Panda from
// URDF through KDL, config/experiment_panda.json, pressing on its plate).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <new>

#include "alloc_counter.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/sim/simulation.hpp"

using teleop::testing::g_allocations;
using teleop::testing::g_counting;

namespace {

using namespace teleop;

struct Case {
  const char* type;  // a built-in controller type's name
  int dof;
};

class NoAllocation : public ::testing::TestWithParam<Case> {};

config::Scenario scenario_for(int dof) {
  std::vector<std::string> sets{"controller.wave.filter_hz=5"};  // read by `wave` only
  if (dof == 7) {
    return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json",
                                 sets);
  }
  if (dof != 2) {
    auto arr = [&](double v) {
      std::string s = "[";
      for (int i = 0; i < dof; ++i) s += (i ? "," : "") + std::to_string(v);
      return s + "]";
    };
    for (const char* side : {"leader", "follower"}) {
      const std::string p = side;
      sets.push_back(p + ".robot.model=planar");
      sets.push_back(p + ".robot.m=" + arr(0.2));
      sets.push_back(p + ".robot.l=" + arr(0.15));
      sets.push_back(p + ".robot.I=" + arr(0.01));
      sets.push_back(p + ".q0=" + arr(0.1));
    }
    sets.push_back("operator.reference.offset=" + arr(0.1));
    sets.push_back("operator.reference.amplitude=" + arr(0.2));
  }
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/paper.json", sets);
}

// The counter itself: it sees malloc, operator new and Eigen's heap vectors (so a 0 below
// means no allocation, not a counter that is blind), in the sanitizer builds as well.
TEST(AllocCounter, SeesEveryKindOfAllocation) {
  g_allocations = 0;
  g_counting = true;
  void* volatile p = std::malloc(64);
  std::free(p);
  auto* volatile q = new int(3);
  delete q;
  Eigen::VectorXd v(100);
  v.setZero();
  g_counting = false;
  EXPECT_GE(g_allocations.load(), 3);
}

TEST_P(NoAllocation, TickAllocatesNothing) {
  const Case c = GetParam();
  const config::Scenario s = scenario_for(c.dof);
  auto leader = config::make_endpoint(s, control::Role::kLeader, c.type);
  auto follower = config::make_endpoint(s, control::Role::kFollower, c.type);
  auto fwd = config::make_delay(s.forward);
  sim::DelayLine line_f(c.dof, fwd->upper_bound(), s.control_period);
  sim::DelayLine line_l(c.dof, fwd->upper_bound(), s.control_period);
  control::DelayRateEstimator est(1.0);
  const double h = s.control_period;
  double max_force = 0.0;  // N, the follower's largest contact force

  auto tick = [&](long k) {
    const double t = static_cast<double>(k) * h;
    leader->measure(k, t, line_f.slot(k));
    follower->measure(k, t, line_l.slot(k));
    bool fresh = false;
    const sim::StateSample& at_f = line_f.received(k, t, fwd->delay(t), h, fresh);
    if (fresh) est.update(t, t - at_f.t);
    const sim::StateSample& at_l = line_l.received(k, t, fwd->delay(t), h, fresh);
    leader->control(at_l, fwd->rate(t), est.value());
    follower->control(at_f, fwd->rate(t), est.value());
    leader->integrate(t);
    follower->integrate(t);
    max_force = std::max(max_force, follower->true_force());
  };
  for (long k = 0; k < 10; ++k) tick(k);  // warm-up, outside the count
  g_allocations = 0;
  g_counting = true;
  // 3 s: past the first arrivals at ~1.3 s; the Panda 6 s: its tool presses on the plate
  // (in contact from about 3.6 s, the KDL Jᵀ F path).
  const long ticks = c.dof == 7 ? 6000 : 3000;
  for (long k = 10; k < ticks; ++k) tick(k);
  g_counting = false;
  // The contact path (KDL Jᵀ F) is the plant's and the endpoint's, the same for every type;
  // `wave` drifts in position (docs/control.md, "Wave variables") and need not reach the plate.
  if (c.dof == 7 && std::string(c.type) != "wave") {
    EXPECT_GT(max_force, 1.0) << "the Panda presses on the plate";
  }
  EXPECT_EQ(g_allocations.load(), 0) << c.type << " dof " << c.dof;
  // The counter itself works (so the zero above means something).
  g_allocations = 0;
  g_counting = true;
  auto* probe = new std::vector<double>(16);
  g_counting = false;
  delete probe;
  EXPECT_GE(g_allocations.load(), 1);
}

// Counts the allocations between tick `from` and tick `to` of a run, then ends it.
class CountingMonitor : public sim::TickMonitor {
 public:
  CountingMonitor(long from, long to) : from_(from), to_(to) {}
  bool observe(long k, double, const sim::Endpoint&, const sim::Endpoint&) noexcept override {
    if (k == from_) {
      g_allocations = 0;
      g_counting = true;
    }
    if (k < to_) return true;
    g_counting = false;
    counted_ = g_allocations.load();
    reached_ = true;
    return false;
  }
  long counted() const { return counted_; }
  bool reached() const { return reached_; }

 private:
  long from_, to_, counted_ = -1;
  bool reached_ = false;
};

// The batch simulator's device boundary (both sides behind it, a two-tick command delay):
// the devices, the command rings and the endpoints fed with the measured state allocate
// nothing in the tick loop, on planar2, the planar chain and the Panda through KDL.
TEST_P(NoAllocation, BoundaryModelAllocatesNothing) {
  const Case c = GetParam();
  config::Scenario s = scenario_for(c.dof);
  s.device.leader_external = s.device.follower_external = true;
  s.device.command_delay_ticks = 2;
  sim::Simulation sim = config::make_simulation(s, c.type);
  CountingMonitor monitor(10, c.dof == 7 ? 6000 : 3000);
  sim.set_monitor(&monitor);
  const sim::SimulationResult r = sim.run(false);
  ASSERT_TRUE(monitor.reached()) << "the run ended early: diverged " << r.diverged;
  EXPECT_EQ(monitor.counted(), 0) << c.type << " dof " << c.dof;
}

std::vector<Case> cases() {
  std::vector<Case> v;
  std::vector<const char*> types;
  for (auto t : control::all_controller_types()) types.push_back(control::controller_type_name(t));
  types.push_back("tdpa");
  types.push_back("wave");  // with the filter on: scenario_for sets controller.wave.filter_hz
  for (const char* t : types)
    for (int dof : {2, 5, 7}) v.push_back({t, dof});
  return v;
}

INSTANTIATE_TEST_SUITE_P(AllControllers, NoAllocation, ::testing::ValuesIn(cases()),
                         [](const auto& info) {
                           return std::string(info.param.type) + "_dof" +
                                  std::to_string(info.param.dof);
                         });

}  // namespace
