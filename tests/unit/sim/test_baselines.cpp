// The two baselines of docs/control.md. Wave variables ("Wave variables"): the transmission's
// stored energy stays >= 0 under any constant delay (Niemeyer & Slotine), and under a varying one
// with the gain f² ≤ 1 − ḋ (Lozano, Chopra & Spong 2002); the 1-DOF loop of docs/sweep.md
// stays bounded at delays where P+d is unstable. TDPA ("TDPA"): each port's observed energy
// stays >= 0 with the passivity controller. Each shown failing where theory allows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "teleop/config/scenario.hpp"
#include "teleop/control/delay_boundary.hpp"
#include "teleop/control/tdpa_controller.hpp"
#include "teleop/control/wave_controller.hpp"
#include "teleop/sim/simulation.hpp"

namespace {

using teleop::control::WaveController;
const std::string kSource = TELEOP_SOURCE_DIR;

/// The energy stored in the wave channel (delay line, gain and filter together):
///   E_k = h Σ_{j≤k} [½(u_l² − v_l²) + ½(v_f² − u_f²)],
/// the power into the channel at the leader's port plus the power in at the follower's
/// (each side: what it sent minus what it used, in wave terms ½(w_out² − w_in²)).
class ChannelEnergy final : public teleop::sim::TickMonitor {
 public:
  explicit ChannelEnergy(double h) : h_(h) {}
  bool observe(long, double, const teleop::sim::Endpoint& leader,
               const teleop::sim::Endpoint& follower) noexcept override {
    const auto& l = dynamic_cast<const WaveController&>(leader.controller());
    const auto& f = dynamic_cast<const WaveController&>(follower.controller());
    const double p = 0.5 * (l.wave_out().squaredNorm() - l.wave_in().squaredNorm()) +
                     0.5 * (f.wave_out().squaredNorm() - f.wave_in().squaredNorm());
    energy_ += h_ * p;
    flow_ += h_ * 0.5 * (l.wave_out().squaredNorm() + f.wave_out().squaredNorm());
    min_ = std::min(min_, energy_);
    return true;
  }
  double min() const { return min_; }
  double energy() const { return energy_; }
  double flow() const { return flow_; }  // the wave energy sent in, for a scale

 private:
  double h_;
  double energy_ = 0.0, flow_ = 0.0, min_ = 0.0;
};

struct WaveRun {
  double min_energy, flow;
  teleop::sim::SimulationResult result;
};

WaveRun run_wave(const std::string& config, std::vector<std::string> sets) {
  sets.push_back("controller.type=wave");
  const teleop::config::Scenario s = teleop::config::load_scenario(kSource + config, sets);
  teleop::sim::Simulation sim = teleop::config::make_simulation(s, "wave");
  ChannelEnergy e(s.control_period);
  sim.set_monitor(&e);
  auto r = sim.run(false);
  return {e.min(), e.flow(), std::move(r)};
}

std::vector<std::string> constant_delay(double d) {
  const std::string v = std::to_string(d);
  return {"delay.forward={\"type\": \"constant\", \"value\": " + v + "}",
          "delay.backward={\"type\": \"constant\", \"value\": " + v + "}"};
}

// Passivity of the transmission for any constant delay: on the paper scenario (2 links,
// operator, wall), with and without the wave filter, at delays from 2 ms to 1.5 s.
TEST(WaveVariables, ChannelEnergyStaysNonNegativeForAnyConstantDelay) {
  for (const double d : {0.002, 0.05, 0.3, 1.0, 1.5}) {
    for (const char* filter : {"0", "5"}) {
      auto sets = constant_delay(d);
      sets.push_back(std::string("controller.wave.filter_hz=") + filter);
      sets.push_back("duration=10");
      const WaveRun r = run_wave("/config/paper.json", sets);
      ASSERT_FALSE(r.result.diverged) << d;
      EXPECT_GT(r.flow, 1e-4) << "the test must move waves, d " << d;
      EXPECT_GE(r.min_energy, -1e-12 * r.flow) << "d " << d << " filter " << filter;
    }
  }
}

/// The 1-DOF loop of docs/sweep.md (config/exact_one_link.json) with a hand that pulls
/// the leader towards a slow sine (K = 1 N·m/rad): bounded input. Returns the largest
/// |q_l| and |q_f| over the last quarter of the run (rad), or +inf when it diverged.
double late_amplitude(const std::string& type, double one_way, std::vector<std::string> sets) {
  if (one_way > 0.0)  // else the caller set the delays
    for (auto& s : constant_delay(one_way)) sets.push_back(s);
  for (const char* s : {"operator.K=1", "operator.reference.amplitude=[0.2]",
                        "operator.reference.omega=1.5", "duration=60"})
    sets.emplace_back(s);
  sets.push_back("controller.type=" + type);
  const teleop::config::Scenario s =
      teleop::config::load_scenario(kSource + "/config/exact_one_link.json", sets);
  const auto r = teleop::config::make_simulation(s, type).run(true);
  if (r.diverged) return INFINITY;
  const auto& log = *r.log;
  const auto& c = log.columns();
  double amp = 0.0;
  for (size_t k = 3 * log.rows() / 4; k < log.rows(); ++k)
    amp = std::max({amp, std::abs(log.row(k)[c.ql]), std::abs(log.row(k)[c.qf])});
  return amp;
}

// P+d with k_b = 4, B = 1, J = 1 has the exact critical one-way delay T_c of docs/sweep.md
// §6; at 2 T_c and 5 T_c its loop grows, the wave loop (b = 1) stays bounded.
TEST(WaveVariables, OneLinkLoopIsBoundedWherePdIsUnstable) {
  teleop::control::LinearLoop loop;
  loop.J = 1.0, loop.kd = 0.0, loop.kb = 4.0, loop.B = 1.0, loop.eta = 1.0;
  const double tc = 0.5 * teleop::control::linear_delay_boundary(loop).round_trip;
  ASSERT_GT(tc, 0.0);
  for (const double factor : {0.5, 2.0, 5.0}) {
    const double pd = late_amplitude("p_d", factor * tc, {});
    const double wave = late_amplitude("wave", factor * tc, {"controller.wave.b=1"});
    EXPECT_LT(wave, 1.0) << "wave, T = " << factor << " T_c";
    if (factor < 1.0)
      EXPECT_LT(pd, 1.0) << "p_d below its boundary";
    else
      EXPECT_GT(pd, 10.0) << "p_d beyond its boundary, T = " << factor << " T_c";
  }
}

/// d(t) = mean + amp sin(ω t + phase) each way (the backward one shifted): max ḋ = amp ω.
std::vector<std::string> sine_delay(double mean, double amp, double omega) {
  auto one = [&](double phase) {
    return "{\"type\": \"sines\", \"mean\": " + std::to_string(mean) +
           ", \"terms\": [{\"amplitude\": " + std::to_string(amp) +
           ", \"omega\": " + std::to_string(omega) + ", \"phase\": " + std::to_string(phase) +
           "}]}";
  };
  return {"delay.forward=" + one(0.0), "delay.backward=" + one(1.0)};
}

// Under a delay varying at up to |ḋ| = 0.2, 0.5, 0.9 (ω = 10 rad/s) the gain f = √(1 − ḋ̂)
// on the estimated rate keeps the stored energy >= 0; without it, at |ḋ| = 0.9 the channel
// hands out more than it was given (Lozano, Chopra & Spong: repeated samples of a slowing
// channel create energy), as the theory allows.
TEST(WaveVariables, DelayGainKeepsTheChannelPassiveUnderAVaryingDelay) {
  for (const double amp : {0.02, 0.05, 0.09}) {
    auto sets = sine_delay(0.3, amp, 10.0);
    sets.push_back("duration=20");
    const WaveRun r = run_wave("/config/paper.json", sets);
    ASSERT_FALSE(r.result.diverged);
    EXPECT_GT(r.flow, 1.0);
    EXPECT_GE(r.min_energy, -1e-12 * r.flow) << "max rate " << amp * 10;
  }
  auto sets = sine_delay(0.3, 0.09, 10.0);
  sets.push_back("duration=20");
  sets.push_back("controller.wave.delay_gain=off");
  const WaveRun off = run_wave("/config/paper.json", sets);
  EXPECT_LT(off.min_energy, -1e-3 * off.flow) << "without the gain the channel must create energy";
}

// The one-link loop with a delay varying about 2 T_c (|ḋ| up to 0.5): P+d grows, the wave
// loop with its gain stays bounded.
TEST(WaveVariables, OneLinkLoopWithTheGainIsBoundedUnderAVaryingDelay) {
  teleop::control::LinearLoop loop;
  loop.J = 1.0, loop.kd = 0.0, loop.kb = 4.0, loop.B = 1.0, loop.eta = 1.0;
  const double tc = 0.5 * teleop::control::linear_delay_boundary(loop).round_trip;
  const double wave = late_amplitude("wave", 0.0, [&] {
    auto s = sine_delay(2.0 * tc, 0.1, 5.0);
    s.emplace_back("controller.wave.b=1");
    return s;
  }());
  const double pd = late_amplitude("p_d", 0.0, sine_delay(2.0 * tc, 0.1, 5.0));
  EXPECT_LT(wave, 1.0);
  EXPECT_GT(pd, 10.0);
}

/// The smallest observed energy of either TDPA port over a run (J).
class PortObservers final : public teleop::sim::TickMonitor {
 public:
  bool observe(long, double, const teleop::sim::Endpoint& leader,
               const teleop::sim::Endpoint& follower) noexcept override {
    using teleop::control::TdpaController;
    for (const auto* e : {&leader, &follower}) {
      const auto& c = dynamic_cast<const TdpaController&>(e->controller());
      min_ = std::min(min_, c.observed());
      flow_ = std::max(flow_, c.energy_in());
    }
    return true;
  }
  double min() const { return min_; }
  double flow() const { return flow_; }  // the larger port input energy at the end (J)

 private:
  double min_ = 0.0, flow_ = 0.0;
};

PortObservers run_tdpa(const std::string& config, std::vector<std::string> sets) {
  sets.push_back("controller.type=tdpa");
  const teleop::config::Scenario s = teleop::config::load_scenario(kSource + config, sets);
  teleop::sim::Simulation sim = teleop::config::make_simulation(s, "tdpa");
  PortObservers o;
  sim.set_monitor(&o);
  EXPECT_FALSE(sim.run(false).diverged);
  return o;
}

// The paper scenario (its sines delays) and a constant 0.5 s: with the passivity
// controller neither port's observer goes below 0; without it (the observers only: the
// pd_d coupling) the ports hand out more energy than the other side put in.
TEST(Tdpa, ObservedEnergyStaysNonNegativeAtBothPortsWithTheController) {
  for (const auto& delays : {std::vector<std::string>{}, constant_delay(0.5)}) {
    auto sets = delays;
    sets.emplace_back("duration=20");
    const PortObservers on = run_tdpa("/config/paper.json", sets);
    EXPECT_GT(on.flow(), 1e-3);
    EXPECT_GE(on.min(), -1e-12);
    sets.emplace_back("controller.tdpa.passivity_controller=off");
    const PortObservers off = run_tdpa("/config/paper.json", sets);
    EXPECT_LT(off.min(), -1e-3) << "without the controller a port must give out more";
  }
}

// The one-link loop beyond P+d's boundary (T = 2 T_c): with TDPA it stays bounded.
TEST(Tdpa, OneLinkLoopIsBoundedWherePdIsUnstable) {
  teleop::control::LinearLoop loop;
  loop.J = 1.0, loop.kd = 0.0, loop.kb = 4.0, loop.B = 1.0, loop.eta = 1.0;
  const double tc = 0.5 * teleop::control::linear_delay_boundary(loop).round_trip;
  EXPECT_LT(late_amplitude("tdpa", 2.0 * tc, {"controller.kd=0"}), 1.0);
  EXPECT_GT(late_amplitude("tdpa", 2.0 * tc,
                           {"controller.kd=0", "controller.tdpa.passivity_controller=off"}),
            10.0);
}

// Bad input names the field (exit 2 in the programs: a ConfigError).
TEST(Baselines, BadParametersNameTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {"controller.wave.b=0", "controller.wave.b"},
      {"controller.wave.b=[1, -2]", "controller.wave.b"},
      {"controller.wave.b=[1, 2, 3]", "controller.wave.b"},  // the arm has 2 joints
      {"controller.wave.filter_hz=600", "controller.wave.filter_hz"},
      {"controller.wave.filter_hz=-1", "controller.wave.filter_hz"},
      {"controller.wave.delay_gain=maybe", "controller.wave.delay_gain"},
      {"controller.tdpa.architecture=position-force", "controller.tdpa.architecture"},
      {"controller.tdpa.passivity_controller=1", "controller.tdpa.passivity_controller"},
  };
  for (const auto& [set, field] : cases) {
    try {
      const auto s = teleop::config::load_scenario(kSource + "/config/paper.json", {set});
      for (const char* type : {"wave", "tdpa"}) teleop::config::make_simulation(s, type);
      ADD_FAILURE() << set << " was accepted";
    } catch (const teleop::config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
