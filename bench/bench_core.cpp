// Benchmarks of the core (issue "Core control library"): one tick of each controller,
// one FLS step, the whole paper scenario per controller, and scaling with DOF and with
// the number of FLS sets. Results and the command line are in docs/results.md.
#include <benchmark/benchmark.h>

#include <string>

#include "teleop/config/scenario.hpp"
#include "teleop/control/fuzzy_system.hpp"
#include "teleop/model/kdl_chain.hpp"
#include "teleop/sim/simulation.hpp"

namespace {

using namespace teleop;

std::string paper_path() { return std::string(TELEOP_SOURCE_DIR) + "/config/paper.json"; }

std::string array_of(int n, double v) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? "," : "") + std::to_string(v);
  return s + "]";
}

/// The paper scenario, or an n-link planar chain version of it: same total reach, each
/// link 0.1 kg and 0.02 kg·m² (with smaller distal inertias the paper's gains make the
/// 5-sub-step RK4 unstable for n ≥ 4, and a diverging run measures NaN arithmetic).
config::Scenario scenario(int dof, int sets = 5) {
  std::vector<std::string> o{"controller.fls.sets_per_input=" + std::to_string(sets)};
  if (dof > 0) {
    for (const char* side : {"leader", "follower"}) {
      const std::string p = side;
      o.push_back(p + ".robot.model=planar");
      o.push_back(p + ".robot.m=" + array_of(dof, 0.1));
      o.push_back(p + ".robot.l=" + array_of(dof, 0.6 / dof));
      o.push_back(p + ".robot.I=" + array_of(dof, 0.02));
      o.push_back(p + ".q0=" + array_of(dof, 0.1));
    }
    o.push_back("operator.reference.offset=" + array_of(dof, 0.1));
    o.push_back("operator.reference.amplitude=" + array_of(dof, 0.05));
    o.push_back("environment.position=0.1");
  }
  return config::load_scenario(paper_path(), o);
}

/// One control tick of both endpoints: measure, delay line, control, integrate.
void run_ticks(benchmark::State& state, const config::Scenario& s, control::ControllerType t) {
  auto leader = config::make_endpoint(s, control::Role::kLeader, control::controller_type_name(t));
  auto follower =
      config::make_endpoint(s, control::Role::kFollower, control::controller_type_name(t));
  auto fwd = config::make_delay(s.forward);
  sim::DelayLine to_f(s.dof(), fwd->upper_bound(), s.control_period);
  sim::DelayLine to_l(s.dof(), fwd->upper_bound(), s.control_period);
  if (t == control::ControllerType::kAfpdD) {  // as the simulator: memberships handed over
    to_f.carry_fls(s.dof(), s.controller.fls.sets_per_input);
    to_l.carry_fls(s.dof(), s.controller.fls.sets_per_input);
  }
  const double h = s.control_period;
  long k = 0;
  for (auto _ : state) {
    const double t_k = static_cast<double>(k) * h;
    leader->measure(k, t_k, to_f.slot(k));
    follower->measure(k, t_k, to_l.slot(k));
    bool fresh;
    double d, rate;
    fwd->delay_and_rate(t_k, d, rate);
    const auto& at_f = to_f.received(k, t_k, d, h, fresh);
    const auto& at_l = to_l.received(k, t_k, d, h, fresh);
    leader->control(at_l, rate, 0.0, &to_f.slot(k));
    follower->control(at_f, rate, 0.0, &to_l.slot(k));
    sim::Endpoint::integrate_pair(*leader, *follower, t_k);
    benchmark::DoNotOptimize(follower->q().data());
    if (++k == 30000) {  // stay inside the scenario's 30 s
      state.PauseTiming();
      leader = config::make_endpoint(s, control::Role::kLeader, control::controller_type_name(t));
      follower =
          config::make_endpoint(s, control::Role::kFollower, control::controller_type_name(t));
      k = 0;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_Tick(benchmark::State& state) {
  const auto t = control::all_controller_types()[static_cast<size_t>(state.range(0))];
  state.SetLabel(control::controller_type_name(t));
  run_ticks(state, scenario(0), t);
}
BENCHMARK(BM_Tick)->DenseRange(0, 4);

void BM_TickDof(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  state.SetLabel("afpd_d, planar n=" + std::to_string(n));
  run_ticks(state, scenario(n), control::ControllerType::kAfpdD);
}
BENCHMARK(BM_TickDof)->Arg(2)->Arg(4)->Arg(7)->Arg(16);

void BM_TickFlsSets(benchmark::State& state) {
  const int sets = static_cast<int>(state.range(0));
  state.SetLabel("afpd_d, planar2, " + std::to_string(sets * sets) + " rules per FLS");
  run_ticks(state, scenario(0, sets), control::ControllerType::kAfpdD);
}
BENCHMARK(BM_TickFlsSets)->Arg(3)->Arg(5)->Arg(7)->Arg(9);

/// One FLS step of one side (2 joints × 2 systems): output and Θ update.
void BM_FlsStep(benchmark::State& state) {
  control::FlsParams p;
  p.sets_per_input = static_cast<int>(state.range(0));
  control::FuzzyCompensator fls(2, p);
  Eigen::VectorXd qd(2), q(2), qd_r(2), q_r(2), e(2), out(2);
  qd << 0.3, -0.2;
  q << 0.4, 1.2;
  qd_r << 0.25, -0.1;
  q_r << 0.5, 1.1;
  e << 0.01, -0.02;
  for (auto _ : state) {
    qd[0] += 1e-9;  // keep the inputs moving
    fls.step(qd_r, q_r, qd, q, e, 1e-3, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetLabel(std::to_string(p.sets_per_input) + " sets per input");
}
BENCHMARK(BM_FlsStep)->Arg(3)->Arg(5)->Arg(7)->Arg(9);

/// The whole 30 s paper scenario (30 001 ticks), as `teleop sim` runs it; arg 1 keeps
/// the per-tick log in memory as `teleop sim` does (no file output in either case).
void BM_PaperScenario(benchmark::State& state) {
  const auto t = control::all_controller_types()[static_cast<size_t>(state.range(0))];
  const bool log = state.range(1) != 0;
  const config::Scenario s = scenario(0);
  double loop_s = 0.0;
  for (auto _ : state) {
    sim::Simulation simulation = config::make_simulation(s, control::controller_type_name(t));
    auto r = simulation.run(log);
    loop_s += r.wall_time_s;
    benchmark::DoNotOptimize(r.metrics.rms_tracking_error);
  }
  // The time includes set-up (endpoints, the stability check's sampling of both profiles);
  // loop_ms is the tick loop alone, what `teleop sim` reports as wall_time_s.
  state.counters["loop_ms"] = 1e3 * loop_s / static_cast<double>(state.iterations());
  state.SetLabel(std::string(control::controller_type_name(t)) + (log ? ", with log" : ""));
  state.counters["realtime_factor"] = benchmark::Counter(
      s.duration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperScenario)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

// ---- The Franka Panda from URDF (issue 14; docs/results.md, "The Franka Panda") ----------

/// config/experiment_panda.json with `substeps` RK4 sub-steps per tick.
config::Scenario panda_scenario(int substeps) {
  return config::load_scenario(std::string(TELEOP_SOURCE_DIR) + "/config/experiment_panda.json",
                               {"physics_substeps=" + std::to_string(substeps)});
}

/// One tick of both Panda endpoints over the whole experiment (approach, pressing cut,
/// lift), by controller and sub-step count.
void BM_PandaTick(benchmark::State& state) {
  const auto t = control::all_controller_types()[static_cast<size_t>(state.range(0))];
  const int substeps = static_cast<int>(state.range(1));
  state.SetLabel(std::string(control::controller_type_name(t)) + ", " + std::to_string(substeps) +
                 " sub-step(s)");
  run_ticks(state, panda_scenario(substeps), t);
}
BENCHMARK(BM_PandaTick)
    ->ArgsProduct({{0, 1, 2, 3, 4}, {1}})
    ->Args({1, 2})
    ->Args({4, 2})
    ->Args({4, 5});

/// The whole 30 s cutting experiment as `teleop sim` runs it (log kept), per controller.
void BM_PandaScenario(benchmark::State& state) {
  const auto t = control::all_controller_types()[static_cast<size_t>(state.range(0))];
  const config::Scenario s = panda_scenario(1);
  double loop_s = 0.0;
  for (auto _ : state) {
    sim::Simulation simulation = config::make_simulation(s, control::controller_type_name(t));
    auto r = simulation.run(true);
    loop_s += r.wall_time_s;
    benchmark::DoNotOptimize(r.metrics.rms_tracking_error);
  }
  state.counters["loop_ms"] = 1e3 * loop_s / static_cast<double>(state.iterations());
  state.SetLabel(control::controller_type_name(t));
  state.counters["realtime_factor"] = benchmark::Counter(
      s.duration * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PandaScenario)->DenseRange(0, 4)->Unit(benchmark::kMillisecond)->MinTime(2.0);

/// Each KDL term of the Panda once, at a moving state (the calibration list).
void BM_PandaTerm(benchmark::State& state) {
  model::UrdfParams u;
  u.file = std::string(TELEOP_SOURCE_DIR) + "/config/robots/panda_cutting.urdf";
  u.base_link = "panda_link0";
  u.tool_link = "cutting_head";
  model::KdlChain arm(u);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.3), qd = Eigen::VectorXd::Constant(7, 0.2),
                  tau = Eigen::VectorXd::Constant(7, 1.0), out(7);
  const int term = static_cast<int>(state.range(0));
  static const char* const kNames[] = {"update only",  "G(q)",           "tool x and v (FK)",
                                       "J^T f",        "q'' full",       "q'' without G",
                                       "M (analysis)", "C q' (analysis)"};
  state.SetLabel(kNames[term]);
  double sink = 0.0;
  for (auto _ : state) {
    q[0] += 1e-9;  // a new state each time: no cached term
    arm.update(q, qd);
    switch (term) {
      case 1:
        arm.gravity(out);
        break;
      case 2:
        sink += arm.ee_position()[0] + arm.ee_velocity()[0];
        break;
      case 3:
        arm.jacobian_transpose_times(model::Vector3(1.0, 2.0, 3.0), out);
        break;
      case 4:
        arm.forward_dynamics(tau, out);
        break;
      case 5:
        arm.forward_dynamics_without_gravity_raw(tau.data(), out.data());
        break;
      case 6:
        sink += arm.mass_matrix(q)(0, 0);
        break;
      case 7:
        sink += arm.coriolis_vector(q, qd)[0];
        break;
      default:
        break;
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::DoNotOptimize(sink);
  }
}
BENCHMARK(BM_PandaTerm)->DenseRange(0, 7);

}  // namespace

BENCHMARK_MAIN();
