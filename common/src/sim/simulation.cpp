#include "teleop/sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "teleop/sim/energy_monitor.hpp"

namespace teleop::sim {

DelayLine::DelayLine(int dof, double max_delay, double period)
    : cap_(static_cast<long>(std::ceil(max_delay / period)) + 2), ring_(static_cast<size_t>(cap_)) {
  for (StateSample& s : ring_) s.resize(dof);
}

const StateSample& DelayLine::received(long k, double t, double d, double h, bool& fresh) noexcept {
  long j = static_cast<long>(std::floor((t - d) / h + 1e-9));
  const bool due = j >= 0;
  if (j < 0) j = 0;                        // before the first arrival: sample 0 (start-up rule)
  if (j > k) j = k;                        // a negative delay cannot see the future
  if (j < k - cap_ + 1) j = k - cap_ + 1;  // beyond the profile's bound: oldest kept
  fresh = due && j > newest_;
  if (fresh) newest_ = j;
  return slot(j);
}

Simulation::Simulation(SimulationSetup setup) : s_(std::move(setup)) {
  if (!s_.leader || !s_.follower || !s_.forward || !s_.backward || !s_.leader_kinematics)
    throw std::invalid_argument("sim::Simulation: every part of the setup is needed");
  if (s_.leader->dof() != s_.follower->dof())
    throw std::invalid_argument("sim::Simulation: leader and follower have different DOF");
  for (const Endpoint* side : {s_.leader.get(), s_.follower.get()}) {
    const Endpoint* d = side == s_.leader.get() ? s_.leader_device.get() : s_.follower_device.get();
    if (d && (!d->is_device() || d->dof() != side->dof() || d->role() != side->role()))
      throw std::invalid_argument("sim::Simulation: a side's device is not a device of its role");
  }
  if (s_.command_delay_ticks < 0)
    throw std::invalid_argument("sim::Simulation: command_delay_ticks < 0");
}

BoundarySide::BoundarySide(Endpoint& endpoint, Endpoint* device, int delay_ticks)
    : endpoint_(endpoint),
      device_(device),
      d_(delay_ticks),
      commands_(device ? static_cast<size_t>(delay_ticks) + 1 : 0, Vector::Zero(endpoint.dof())) {
  measured_.resize(endpoint.dof());
}

void BoundarySide::measure(long k, double t, StateSample& out) noexcept {
  if (!device_) {
    endpoint_.measure(k, t, out);
    return;
  }
  device_->measure(k, t, measured_);
  endpoint_.set_measured(k, t, measured_.q, measured_.qd, measured_.force, out);
}

void BoundarySide::command(long k) noexcept {
  if (!device_) return;
  const long slots = static_cast<long>(commands_.size());
  commands_[static_cast<size_t>(k % slots)] = endpoint_.tau();
  if (k < d_)
    device_->apply_hold();  // no command has reached the device yet
  else  // a non-finite command (a diverging run) is refused: the last effort stays
    device_->apply_command(commands_[static_cast<size_t>((k - d_) % slots)]);
}

SaturationCounts BoundarySide::saturation() const noexcept {
  SaturationCounts c = endpoint_.saturation();
  if (device_) c.torque_ticks += device_->saturation().torque_ticks;
  return c;
}

namespace {

// One row of the `teleop sim` CSV (docs/simulation.md §5) at tick time t.
void fill_row(double* row, const Columns& cols, double t, const Endpoint& leader,
              const BoundarySide& follower_side, const StateSample& at_follower,
              const StateSample& at_leader, double d_f, double d_b, const EnergyMonitor& energy) {
  const Endpoint& follower = follower_side.endpoint();
  row[cols.t] = t;
  for (int i = 0; i < leader.dof(); ++i) {
    row[cols.ql + i] = leader.q()[i];
    row[cols.dql + i] = leader.qd()[i];
    row[cols.qf + i] = follower.q()[i];
    row[cols.dqf + i] = follower.qd()[i];
    row[cols.ql_rx + i] = at_follower.q[i];
    row[cols.qf_rx + i] = at_leader.q[i];
    row[cols.taul + i] = leader.tau()[i];
    row[cols.tauf + i] = follower.tau()[i];
    row[cols.xil + i] = leader.outputs().xi[i];
    row[cols.xif + i] = follower.outputs().xi[i];
  }
  row[cols.fe] = follower_side.true_force();
  row[cols.fe_meas] = follower.measured_force();
  row[cols.d_fwd] = d_f;
  row[cols.d_bwd] = d_b;
  row[cols.e_follower] = energy.e_follower();
  row[cols.e_leader] = energy.e_leader();
}

// The result before the first tick: the controller, the planned ticks, the channel checks
// of Theorem 1, and room for the log and the cut path when they are kept.
SimulationResult begin_result(const SimulationSetup& s, long K, bool keep_log) {
  SimulationResult r;
  r.controller = s.controller;
  r.ticks = K;
  const double bound = s.theorem1_bound;
  r.forward = control::check_channel(*s.forward, bound, s.stability_mu, K, s.period);
  r.backward = control::check_channel(*s.backward, bound, s.stability_mu, K, s.period);
  if (keep_log) {
    r.log.emplace(s.leader->dof());
    r.log->reserve(static_cast<size_t>(K + 1));
    if (s.cut) r.cut_path.reserve(static_cast<size_t>(K + 1));
  }
  return r;
}

// After the row of tick k < K: false, with the reason and the ticks run in r, when the run
// diverged (or went NaN) or *stop was set.
bool keep_going(long k, const Endpoint& leader, const Endpoint& follower,
                const std::atomic<bool>* stop, SimulationResult& r) {
  const double vmax =
      std::max(leader.qd().cwiseAbs().maxCoeff(), follower.qd().cwiseAbs().maxCoeff());
  if (!(vmax < Simulation::kDivergedVelocity)) {  // NaN compares false too
    r.diverged = true;
    r.ticks = k;
    return false;
  }
  if (stop && stop->load(std::memory_order_relaxed)) {
    r.interrupted = true;
    r.ticks = k;
    return false;
  }
  return true;
}

}  // namespace

SimulationResult Simulation::run(bool keep_log, const std::function<void(long, long)>& progress,
                                 const std::atomic<bool>* stop) {
  if (ran_) throw std::logic_error("sim::Simulation::run: one run per instance");
  ran_ = true;
  const int n = s_.leader->dof();
  const double h = s_.period;
  const long K = std::lround(s_.duration / h);
  Endpoint* const leader = s_.leader.get();
  Endpoint* const follower = s_.follower.get();
  BoundarySide lside(*leader, s_.leader_device.get(), s_.command_delay_ticks);
  BoundarySide fside(*follower, s_.follower_device.get(), s_.command_delay_ticks);
  const delay::DelayProfile* const fwd = s_.forward.get();
  const delay::DelayProfile* const bwd = s_.backward.get();
  DelayLine to_follower(n, fwd->upper_bound(), h), to_leader(n, bwd->upper_bound(), h);
  // One FLS configuration for both sides: each side's local memberships travel with its
  // samples and the other side's FLS uses them for its remote inputs (FlsMemberships).
  if (leader->controller().fuzzy() && follower->controller().fuzzy()) {
    to_follower.carry_fls(n, s_.params.fls.sets_per_input);
    to_leader.carry_fls(n, s_.params.fls.sets_per_input);
  }
  EnergyMonitor energy(std::move(s_.leader_kinematics), *follower->environment());

  SimulationResult r = begin_result(s_, K, keep_log);
  const Columns cols(n);
  MetricsAccumulator metrics(MetricsAccumulator::settle_tick(s_.duration, h));
  control::DelayRateEstimator est_l(s_.params.eta_cutoff_hz), est_f(s_.params.eta_cutoff_hz);
  const long progress_every = std::max(1L, K / 20);
  std::optional<CutMetricsAccumulator> cut;
  if (s_.cut) cut.emplace(*s_.cut);

  const auto start = std::chrono::steady_clock::now();
  for (long k = 0; k <= K; ++k) {
    const double t = static_cast<double>(k) * h;
    // 1. measure and send.
    lside.measure(k, t, to_follower.slot(k));
    fside.measure(k, t, to_leader.slot(k));
    // 2. receive: zero-order hold of the sample sent at or before t − d(t).
    double d_f, d_b, rate_f, rate_b;
    fwd->delay_and_rate(t, d_f, rate_f);
    bwd->delay_and_rate(t, d_b, rate_b);
    bool new_f = false, new_l = false;
    const StateSample& at_follower = to_follower.received(k, t, d_f, h, new_f);
    const StateSample& at_leader = to_leader.received(k, t, d_b, h, new_l);
    // 3. held torques. The estimator sees the measured delay t_k − t_send of each sample
    // when it arrives.
    if (new_f) est_f.update(t, t - at_follower.t);
    if (new_l) est_l.update(t, t - at_leader.t);
    leader->control(at_leader, rate_b, est_l.value(), &to_follower.slot(k));
    follower->control(at_follower, rate_f, est_f.value(), &to_leader.slot(k));
    const double fe = fside.true_force();

    // 4. energies, metrics and the row. The follower's model is at the tick state (control()).
    if (cut) {
      const model::Vector3 x = follower->robot().ee_position();
      cut->add(x, fe);
      if (keep_log) r.cut_path.append(t, x, fe, cut->cutting());
    }
    energy.observe(follower->robot(), follower->q(), follower->qd(), fe, at_follower.q,
                   at_follower.qd);
    metrics.add(k, (leader->q() - follower->q()).norm(), (at_follower.q - follower->q()).norm(),
                energy.e_follower(), energy.e_leader(), fe);
    if (keep_log)
      fill_row(r.log->append(), cols, t, *leader, fside, at_follower, at_leader, d_f, d_b, energy);
    energy.advance(h);
    if (monitor_ && !monitor_->observe(k, t, *leader, *follower)) {
      r.stopped_by_monitor = true;
      r.ticks = k;
      break;
    }
    if (k == K || !keep_going(k, *leader, *follower, stop, r)) break;
    // 5. integrate both plants over [t_k, t_k + h]; behind a boundary, the device's with
    // the command of tick k − d.
    lside.command(k);
    fside.command(k);
    Endpoint::integrate_pair(lside.plant(), fside.plant(), t);
    if (progress && k % progress_every == 0) progress(k, K);
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.metrics = metrics.result();
  if (cut) r.cut = cut->result();
  r.saturation = {lside.saturation(), fside.saturation()};
  return r;
}

}  // namespace teleop::sim
