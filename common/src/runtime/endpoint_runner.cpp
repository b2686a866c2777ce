#include "teleop/runtime/endpoint_runner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "teleop/io/summary.hpp"
#include "teleop/runtime/csv_log_writer.hpp"
#include "teleop/runtime/latency_histogram.hpp"
#include "teleop/runtime/peer_protocol.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/sim/energy_monitor.hpp"
#include "teleop/sim/simulation.hpp"
#include "teleop/transport/dds_state_link.hpp"
#include "teleop/transport/transport_factory.hpp"

namespace teleop::runtime {
namespace {

using control::Role;
using transport::WireState;

const char* fault_name(std::uint8_t f) noexcept {
  switch (f) {
    case kFaultDuplicatePeer:
      return "duplicate_peer";
    case kFaultNoPeer:
      return "no_peer";
    case kFaultCredentialsExpired:
      return "credentials_expired";
    default:
      return "none";
  }
}

// What the tick shares with the status thread: written by the tick with relaxed stores,
// read at 10 Hz. A report may mix two consecutive ticks; nothing decides on it.
struct LiveStatus {
  std::atomic<std::uint8_t> mode{transport::kWireStarting}, fault{kFaultNone};
  std::atomic<double> run_time{0.0}, coupling{1.0}, delay{0.0}, tracking_error{0.0};
  std::atomic<std::uint64_t> ticks{0}, overruns{0}, rejected{0}, safe_holds{0}, lost{0};

  /// The status thread's part: the newest values into a report.
  void fill(transport::StatusReport& r) const noexcept {
    r.mode = mode.load();
    r.fault = fault.load();
    r.run_time_s = run_time.load();
    r.coupling = coupling.load();
    r.measured_delay_s = delay.load();
    r.tracking_error = tracking_error.load();
    r.ticks = ticks.load();
    r.overruns = overruns.load();
    r.rejected = rejected.load();
    r.safe_hold_entries = safe_holds.load();
    r.lost = lost.load();
  }

  /// The loop's part, once a tick: relaxed stores the status thread reads.
  void publish(const PeerProtocol& p, std::uint8_t fault_now, double t, double coupling_now,
               double delay_now, double error, long ticks_run) noexcept {
    constexpr auto r = std::memory_order_relaxed;
    mode.store(p.mode(), r);
    fault.store(fault_now, r);
    run_time.store(t, r);
    coupling.store(coupling_now, r);
    delay.store(delay_now, r);
    tracking_error.store(error, r);
    ticks.store(static_cast<std::uint64_t>(ticks_run), r);
    rejected.store(p.rejected(), r);
    safe_holds.store(p.safe_hold_entries(), r);
    lost.store(p.lost(), r);
  }
};

// The fault to report (WireFault) at run time t: the protocol's, except that a peer lost when
// the credentials expired (at expired_at, run time s) is that: in safe-hold after the expiry,
// the peer last heard (or, never heard, the hold entered) no earlier than `grace` s before it
// (a hold of another cause just before the expiry still ends there). The DDS Security plugins
// ended the matches (docs/security.md, "Lifetime and rotation"). A duplicate peer stays that.
std::uint8_t endpoint_fault(const PeerProtocol& p, double t, double lost_at, double expired_at,
                            double grace) noexcept {
  const std::uint8_t f = p.fault();
  if (f != kFaultDuplicatePeer && p.mode() == transport::kWireSafeHold && t >= expired_at &&
      lost_at >= expired_at - grace)
    return kFaultCredentialsExpired;
  return f;
}

// The CSV columns of one side (the `teleop sim` columns that side knows, then the runtime's
// own): see docs/runtime.md.
std::vector<std::string> side_columns(Role role, int n) {
  std::vector<std::string> c{"t"};
  auto group = [&](const char* name) {
    for (int i = 1; i <= n; ++i) c.push_back(std::string(name) + "_" + std::to_string(i));
  };
  if (role == Role::kLeader) {
    for (const char* g : {"ql", "dql", "qf_rx", "taul", "xil"}) group(g);
    for (const char* x : {"fe_rx", "d_bwd"}) c.emplace_back(x);
  } else {
    for (const char* g : {"qf", "dqf", "ql_rx", "tauf", "xif"}) group(g);
    for (const char* x : {"fe", "fe_meas", "d_fwd", "e_follower", "e_leader"}) c.emplace_back(x);
  }
  for (const char* x : {"mode", "coupling", "rx_seq", "wake_late_us"}) c.emplace_back(x);
  return c;
}

nlohmann::json percentiles_us(const LatencyHistogram& h, bool p999) {
  nlohmann::json j{{"p50", h.percentile(0.5)}, {"p99", h.percentile(0.99)}};
  if (p999) j["p999"] = h.percentile(0.999);
  j["max"] = h.max();
  j["count"] = h.count();
  return j;
}

// Delays in seconds from a histogram in µs.
nlohmann::json delay_stats_s(const LatencyHistogram& h) {
  if (h.count() == 0) return nlohmann::json{{"count", 0}};
  return {{"p1", h.percentile(0.01) * 1e-6},
          {"p50", h.percentile(0.5) * 1e-6},
          {"p99", h.percentile(0.99) * 1e-6},
          {"max", h.max() * 1e-6},
          {"count", h.count()}};
}

// What the controller sends besides the state: the wave and the port energy (docs/transport.md,
// "Wire version").
void put_port_data(const control::ControlOutputs& out, int n, WireState& tx) noexcept {
  for (int i = 0; i < n; ++i) tx.wave[static_cast<std::size_t>(i)] = out.wave_tx[i];
  tx.energy = out.energy_tx;
}

void report_wire_version(const std::string& program, const PeerProtocol& protocol) {
  if (const auto n = protocol.count(RejectReason::kWireVersion); n > 0)
    std::cerr << program << ": refused " << n << " samples of another wire version (this "
              << "program " << transport::kWireVersion
              << "; docs/transport.md): build all programs from one tree\n";
}

// The remote side as the controller sees it: the newest accepted sample (zero-order hold)
// and the delay measured on it (docs/runtime.md, "Delay measurement").
struct RemoteView {
  RemoteView(int n, bool clock_sync, double cutoff_hz) : clock_sync(clock_sync), estimator(cutoff_hz) {
    sample.resize(n);
  }

  void take(const WireState& s, double t) noexcept {
    const int n = static_cast<int>(sample.q.size());
    sample.seq = static_cast<long>(s.seq);
    sample.t = static_cast<double>(s.t_send_ns - real_t0) * 1e-9;
    sample.q = Eigen::Map<const Eigen::VectorXd>(s.q.data(), n);
    sample.qd = Eigen::Map<const Eigen::VectorXd>(s.qd.data(), n);
    sample.wave = Eigen::Map<const Eigen::VectorXd>(s.wave.data(), n);
    sample.energy = s.energy;
    sample.force = s.n_force > 0 ? s.force[0] : 0.0;
    echo_seq = s.seq;
    echo_t_send = s.t_send_ns;
    echo_t_receive = s.t_receive_ns;
    const double d_one_way = static_cast<double>(s.t_receive_ns - s.t_send_ns) * 1e-9;
    one_way.add(d_one_way * 1e6);
    double d_rtt = std::numeric_limits<double>::quiet_NaN();
    if (s.echo_seq >= 0 && s.echo_t_send_ns > 0) {
      d_rtt = 0.5 * static_cast<double>(s.t_receive_ns - s.echo_t_send_ns - s.echo_hold_ns) * 1e-9;
      rtt_half.add(d_rtt * 1e6);
    }
    const double d = clock_sync ? d_one_way : d_rtt;
    if (std::isfinite(d)) {
      measured_delay = d;
      estimator.update(t, d);
    }
  }

  std::int64_t real_t0 = 0;  // CLOCK_REALTIME of run time 0, set once the origin is fixed
  bool clock_sync;
  sim::StateSample sample;
  double measured_delay = 0.0;
  control::DelayRateEstimator estimator;
  LatencyHistogram one_way{250'000, 20.0};  // µs, 20 µs bins up to 5 s
  LatencyHistogram rtt_half{250'000, 20.0};
  std::int64_t echo_seq = -1, echo_t_send = 0, echo_t_receive = 0;
};

// One row of side_columns(), in that order; no allocation (the writer's ring is sized).
void write_log_row(CsvLogWriter& log, double t, const sim::Endpoint& ep, const RemoteView& remote,
                   const sim::EnergyMonitor* energy, std::uint8_t mode, double coupling,
                   double late_us) noexcept {
  CsvLogWriter::Row* row = log.begin_row();
  if (row == nullptr) return;  // the writer counts the rows it had no room for
  double* r = row->data();
  int c = 0;
  auto put = [&](const Eigen::VectorXd& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i) r[c++] = v[i];
  };
  r[c++] = t;
  put(ep.q());
  put(ep.qd());
  put(remote.sample.q);
  put(ep.tau());
  put(ep.outputs().xi);
  if (ep.role() == Role::kLeader) {
    r[c++] = remote.sample.force;
  } else {
    r[c++] = ep.true_force();
    r[c++] = ep.measured_force();
  }
  r[c++] = remote.measured_delay;
  if (energy != nullptr) {
    r[c++] = energy->e_follower();
    r[c++] = energy->e_leader();
  }
  r[c++] = mode;
  r[c++] = coupling;
  r[c++] = static_cast<double>(remote.echo_seq);
  r[c++] = late_us;
  log.commit();
}

PeerProtocolConfig protocol_config(const config::Scenario& s, const EndpointRunOptions& o,
                                   double max_delay, const Eigen::VectorXd& remote_q0) {
  const config::RuntimeSpec& rt = s.runtime;
  PeerProtocolConfig c;
  c.pair = o.pair;
  c.remote_role = o.role == Role::kLeader ? transport::kWireFollower : transport::kWireLeader;
  c.dof = s.dof();
  c.period = s.control_period;
  c.joint_limit = rt.joint_limit;
  c.velocity_limit = rt.velocity_limit;
  c.position_step_limit = rt.position_step_limit;
  c.force_limit = rt.force_limit;
  c.max_delay = max_delay;
  c.max_clock_offset = rt.max_clock_offset;
  c.clock_sync = rt.clock_sync;
  c.watchdog_timeout = rt.watchdog_timeout;
  c.rearm_time = rt.rearm_time;
  c.rearm_ramp = rt.rearm_ramp;
  c.t0_realtime_ns = o.start_at_ns;
  for (int i = 0; i < c.dof; ++i) c.initial_q[static_cast<std::size_t>(i)] = remote_q0[i];
  return c;
}

// What the receive side saw, for <role>.json (docs/runtime.md, "Files"): the protocol's
// counters by reason and the transport's drops before any check.
nlohmann::json receive_side_json(const PeerProtocol& protocol, const transport::StateLink& link) {
  nlohmann::json rej{{"total", protocol.rejected()}};
  for (int r = 0; r < static_cast<int>(RejectReason::kCount); ++r)
    rej[reject_reason_name(static_cast<RejectReason>(r))] =
        protocol.count(static_cast<RejectReason>(r));
  rej["mailbox_overflow"] = link.overflowed();
  // Dropped by the transport before any check (a sequence over its IDL bound, Fast DDS only).
  rej["over_bound"] = link.malformed();
  // Dropped by the transport for a key of another pair, or at its resource limits (issue 22).
  rej["foreign_key"] = link.foreign_keys();
  rej["resource_limits"] = link.over_limits();
  nlohmann::json holds = nlohmann::json::object();
  for (int r = 0; r < static_cast<int>(HoldReason::kCount); ++r)
    holds[hold_reason_name(static_cast<HoldReason>(r))] =
        protocol.holds(static_cast<HoldReason>(r));
  return {{"rejected", rej},
          {"accepted", protocol.accepted()},
          {"lost", protocol.lost()},
          {"safe_hold_entries", protocol.safe_hold_entries()},
          {"safe_hold", holds},
          {"sessions", protocol.sessions()},
          {"resyncs", protocol.resyncs()},
          {"duplicate_peer_episodes", protocol.duplicate_episodes()},
          {"peer_heard", protocol.peer_heard()},
          {"peer_stopped", protocol.peer_stopped()},
          {"samples_received", link.received()},
          {"mode_at_end", transport::wire_mode_name(protocol.mode())}};
}

}  // namespace

int run_endpoint(const config::Scenario& s, const EndpointRunOptions& o,
                 const std::shared_ptr<transport::Bus>& bus, const std::atomic<bool>& stop) {
  const bool is_leader = o.role == Role::kLeader;
  const char* role = is_leader ? "leader" : "follower";
  const std::string program = std::string("teleop-") + role;
  const int n = s.dof();
  const double h = s.control_period;
  const auto h_ns = static_cast<std::int64_t>(std::llround(h * 1e9));
  const long K = std::lround(o.duration / h);
  const std::string& type = s.controller_type;
  const char* out_topic = is_leader ? transport::kLeaderStateTopic : transport::kFollowerStateTopic;
  const char* in_topic =
      is_leader ? transport::kFollowerDelayedTopic : transport::kLeaderDelayedTopic;

  // --- configuration time: everything is built and sized here --------------------------
  auto ep = config::make_endpoint(s, o.role, type);
  sim::StateSample own;
  own.resize(n);
  const auto remote_profile = config::make_delay(is_leader ? s.backward : s.forward);
  std::unique_ptr<sim::EnergyMonitor> energy;
  if (!is_leader)
    energy = std::make_unique<sim::EnergyMonitor>(config::make_robot(s.leader.robot),
                                                  *ep->environment());
  PeerProtocol protocol(protocol_config(s, o, remote_profile->upper_bound(),
                                        is_leader ? s.follower.q0 : s.leader.q0));
  // The remote side's configured initial state, as the batch simulator's sample 0: q0 at
  // rest and, from the follower, the force its sensor reads there (system.md).
  RemoteView remote(n, s.runtime.clock_sync, s.controller.eta_cutoff_hz);
  config::make_endpoint(s, is_leader ? Role::kFollower : Role::kLeader, type)
      ->measure(0, 0.0, remote.sample);
  LatencyHistogram wake_late(100'000, 1.0);  // µs, 1 µs bins up to 100 ms
  // µs from the wake-up to the end of the tick's integration: what one tick costs (the
  // Panda's KDL model beside the 2-link arm, bench/runtime_bench.sh --panda).
  LatencyHistogram tick_work(100'000, 1.0);
  Eigen::VectorXd q_hold = ep->q();

  std::unique_ptr<transport::StateLink> link;
  std::unique_ptr<transport::StatusWriter> status_out;
  try {
    link = transport::make_state_link(bus, out_topic, in_topic, o.pair);
    status_out = bus->status_writer();
  } catch (const transport::DdsError& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return kExitDds;
  }
  const std::string csv_path = o.out_dir + "/" + role + ".csv";
  std::unique_ptr<CsvLogWriter> log;
  try {
    log = std::make_unique<CsvLogWriter>(csv_path, side_columns(o.role, n));
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return kExitFailure;
  }

  // --- wait for the channel, then fix the time origin ------------------------------------
  if (!o.quiet) std::cerr << program << ": waiting for the channel's DDS endpoints\n";
  // In slices of 100 ms so that SIGINT/SIGTERM during the wait is honoured at once.
  const auto match_end = std::chrono::steady_clock::now() +
                         std::chrono::milliseconds(std::llround(o.match_timeout * 1e3));
  bool matched = false;
  while (!matched && !stop.load() && std::chrono::steady_clock::now() < match_end)
    matched = link->wait_matched(std::chrono::milliseconds(100));
  if (stop.load()) {
    log->close();
    return kExitOk;
  }
  if (!matched) {
    std::cerr << program << ": no DDS peer within " << o.match_timeout << " s: " << out_topic
              << " has no reader or " << in_topic
              << " no writer (is teleop-channel running on the same domain with the same "
                 "DDS configuration? Cyclone and Fast DDS programs need the matching "
                 "CYCLONEDDS_URI and TELEOP_FASTDDS_PROFILES)\n";
    log->close();
    return kExitDds;
  }
  std::int64_t mono_t0, real_t0;
  if (o.start_at_ns > 0) {
    real_t0 = o.start_at_ns;
    mono_t0 = monotonic_from_realtime(real_t0);
  } else {
    // Own origin: the next whole millisecond (the channel uses its own origin too).
    mono_t0 = (monotonic_ns() / 1'000'000 + 1) * 1'000'000;
    real_t0 = realtime_ns() + (mono_t0 - monotonic_ns());
  }
  long k0 = 0;
  const std::int64_t late_start = monotonic_ns() - mono_t0;
  if (late_start > 0) {
    k0 = static_cast<long>(late_start / h_ns) + 1;
    std::cerr << program << ": matched " << static_cast<double>(late_start) * 1e-9
              << " s after --start-at; starting at tick " << k0 << "\n";
  }
  if (k0 > K) {
    std::cerr << program << ": the run (" << o.duration << " s from --start-at) was over before "
              << "the DDS endpoints matched; no tick ran\n";
    log->close();
    return kExitFailure;
  }
  remote.real_t0 = real_t0;
  // Run time at which the credentials expire; never without them.
  const double expired_at =
      o.credentials_not_after_s > 0
          ? static_cast<double>(o.credentials_not_after_s * 1'000'000'000 - real_t0) * 1e-9
          : std::numeric_limits<double>::infinity();
  double hold_since = -1.0, last_heard = -1.0;  // run times of the last hold, the last sample
  std::uint8_t fault = kFaultNone;

  // --- status thread: teleop/status at 10 Hz and a progress line a second ------------------
  LiveStatus live;
  std::atomic<bool> status_stop{false};
  std::atomic<std::uint64_t> report_failures{0};
  auto status_report = [&](transport::StatusReport& r) {
    r.role = role;
    r.pair = o.pair;
    r.samples_received = link->received();
    if (!status_out->publish(r)) report_failures.fetch_add(1, std::memory_order_relaxed);
  };
  std::thread status_thread([&] {
    transport::StatusReport r;
    for (int tick = 1; !status_stop.load(); ++tick) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      live.fill(r);
      status_report(r);
      if (!o.quiet && tick % 10 == 0) {
        std::fprintf(stderr,
                     "%s [%s]: t=%.1f s %s coupling=%.2f delay=%.1f ms error=%.4f rad "
                     "rejected=%llu lost=%llu overruns=%llu%s%s\n",
                     program.c_str(), o.transport.c_str(), r.run_time_s,
                     transport::wire_mode_name(r.mode), r.coupling, r.measured_delay_s * 1e3,
                     r.tracking_error, static_cast<unsigned long long>(r.rejected),
                     static_cast<unsigned long long>(r.lost),
                     static_cast<unsigned long long>(r.overruns), r.fault ? " fault=" : "",
                     r.fault ? fault_name(r.fault) : "");
      }
    }
  });

  // --- the loop ----------------------------------------------------------------------------
  WireState rx, best, tx;
  tx.pair = o.pair;
  tx.role = is_leader ? transport::kWireLeader : transport::kWireFollower;
  tx.session = new_session_id();
  tx.n_joints = n;
  tx.n_force = 1;
  std::uint64_t overruns = 0, publish_failures = 0, late_unpublished = 0;
  bool diverged = false, interrupted = false;
  long k = k0;
  const bool know_rate = o.start_at_ns > 0;  // the channel's profile shares our t origin
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::int64_t spin_ns = std::int64_t{o.spin_us} * 1000;

  // Cyclone's receive threads stamp the arrival times and fill the mailbox: real-time, at
  // the loop's priority by default (--rx-priority), so that other processes' loops do not
  // delay them (docs/runtime.md; one below or one above the loop measured worse at 10
  // pairs). After matching: the threads name themselves only once running.
  const int rx_promoted = promote_dds_receive_threads(program.c_str(), o.rx_priority, o.quiet);
  // After the helper threads started; what it obtained goes into <role>.json "realtime".
  RealtimeStatus rt = enter_realtime(program.c_str(), o.rt_priority, o.quiet);
  rt.receive_threads_promoted = o.rx_priority > 0 ? rx_promoted : -1;
  for (; k <= K; ++k) {
    // 1. sleep to the absolute deadline; measure the local state at t_k.
    const std::int64_t deadline = mono_t0 + k * h_ns;
    if (spin_ns > 0) {
      sleep_until_monotonic(deadline - spin_ns);
      while (monotonic_ns() < deadline) {
      }
    } else {
      sleep_until_monotonic(deadline);
    }
    const std::int64_t woke = monotonic_ns();
    const double late_us = static_cast<double>(woke - deadline) * 1e-3;
    wake_late.add(late_us);
    const double t = static_cast<double>(k) * h;
    ep->measure(k, t, own);

    // 2. receive: every waiting sample goes through the protocol, oldest first; the newest
    // accepted one is held (zero-order hold of the last accepted one otherwise).
    bool got = false;
    while (link->take_next(rx)) {
      if (protocol.offer(rx, t)) {
        best = rx;
        got = true;
      }
    }
    if (got) {
      remote.take(best, t);
      last_heard = t;
    }

    // 3. modes: watchdog, duplicate peer, restart → safe-hold; flowing again → ramped re-arm.
    const PeerProtocol::Step step = protocol.update(t);
    if (step.entered_safe_hold) {
      q_hold = ep->q();
      hold_since = t;
    }
    fault = endpoint_fault(protocol, t, protocol.peer_heard() ? last_heard : hold_since, expired_at,
                           s.runtime.watchdog_timeout);
    if (step.entered_safe_hold || step.session_changed) remote.estimator.reset();
    const double coupling = protocol.coupling();

    // 4. held torques (the controller is frozen in safe-hold).
    if (coupling > 0.0)
      ep->control(remote.sample, know_rate ? remote_profile->rate(t) : nan,
                  remote.estimator.value());
    if (coupling < 1.0) ep->hold(coupling, q_hold);

    // 5. publish the own sample: the state at t_k, the torque applied from t_k.
    tx.seq = k;
    tx.mode = protocol.mode();
    for (int i = 0; i < n; ++i) {
      const auto j = static_cast<std::size_t>(i);
      tx.q[j] = own.q[i];
      tx.qd[j] = own.qd[i];
      tx.tau[j] = ep->tau()[i];
    }
    put_port_data(ep->outputs(), n, tx);
    tx.force[0] = own.force;
    tx.echo_seq = remote.echo_seq;
    tx.echo_t_send_ns = remote.echo_t_send;
    tx.t_send_ns = realtime_ns();
    tx.echo_hold_ns = remote.echo_seq >= 0 ? tx.t_send_ns - remote.echo_t_receive : 0;
    // A tick far behind its deadline (the loop catching up after a stall) is not sent: its
    // state is old news, and a burst of them would run the receivers' seq ahead of the
    // time they can explain (the protocol allows watchdog_timeout / 2 of lateness).
    if (late_us * 1e-6 < 0.5 * s.runtime.watchdog_timeout) {
      if (!link->publish(tx)) ++publish_failures;
    } else {
      ++late_unpublished;
    }

    // 6. the log row and the live status.
    if (energy)
      energy->observe(ep->robot(), ep->q(), ep->qd(), ep->true_force(), remote.sample.q,
                      remote.sample.qd);
    write_log_row(*log, t, *ep, remote, energy.get(), protocol.mode(), coupling, late_us);
    if (energy) energy->advance(h);
    live.publish(protocol, fault, t, coupling, remote.measured_delay,
                 (ep->q() - remote.sample.q).norm(), k - k0 + 1);

    if (k == K) break;
    if (!(ep->qd().cwiseAbs().maxCoeff() < sim::Simulation::kDivergedVelocity)) {
      diverged = true;
      break;
    }
    if (stop.load(std::memory_order_relaxed)) {
      interrupted = true;
      break;
    }
    // 7. integrate the plant over [t_k, t_k + h].
    ep->integrate(t);
    const std::int64_t done = monotonic_ns();
    tick_work.add(static_cast<double>(done - woke) * 1e-3);
    if (done > deadline + h_ns) live.overruns.store(++overruns, std::memory_order_relaxed);
  }

  // --- stop: tell the remote side, flush, summarize ------------------------------------------
  tx.mode = transport::kWireStopped;
  tx.seq = k + 1;
  tx.t_send_ns = realtime_ns();
  if (!link->publish(tx)) ++publish_failures;
  status_stop.store(true);
  status_thread.join();
  {
    transport::StatusReport r;
    r.mode = transport::kWireStopped;
    r.fault = fault;
    r.run_time_s = static_cast<double>(k) * h;
    r.ticks = static_cast<std::uint64_t>(k - k0 + 1);
    r.overruns = overruns;
    r.rejected = protocol.rejected();
    r.safe_hold_entries = protocol.safe_hold_entries();
    r.lost = protocol.lost();
    status_report(r);
  }
  const bool log_ok = log->close();
  protocol.set_count(RejectReason::kPair, link->other_pair());
  const bool expired = fault == kFaultCredentialsExpired;
  const bool no_peer = fault == kFaultNoPeer;
  const bool duplicate = protocol.duplicate_episodes() > 0;

  nlohmann::json j;
  j["role"] = role;
  j["transport"] = o.transport;
  j["transport_config"] = transport::transport_config(o.transport);
  j["security"] = security_json(o.security_identity);
  j["pair"] = o.pair;
  j["session"] = std::to_string(tx.session);  // a string: JSON numbers lose 64-bit ids
  j["controller"] = type;
  j["start_at_ns"] = real_t0;
  j["first_tick"] = k0;
  j["ticks"] = k - k0 + 1;
  j["duration_s"] = static_cast<double>(k) * h;
  j["interrupted"] = interrupted;
  j["diverged"] = diverged;
  j["clock_sync"] = s.runtime.clock_sync ? "synchronized" : "none";
  j["period_jitter_us"] = percentiles_us(wake_late, true);
  j["tick_work_us"] = percentiles_us(tick_work, true);
  j["realtime"] = realtime_json(rt);
  j["overruns"] = overruns;
  j["publish_failures"] = publish_failures;  // own samples the middleware refused
  j["late_unpublished"] = late_unpublished;  // ticks too late to be worth sending
  j["report_failures"] = report_failures.load();  // status reports it refused
  j.update(receive_side_json(protocol, *link));
  // The ticks this side's actuator limits acted (docs/models.md §7).
  j["saturation"] = io::saturation_json(ep->saturation(), is_leader);
  j["fault"] = duplicate ? "duplicate_peer" : fault_name(fault);
  j["measured_delay_s"] = {{"one_way", delay_stats_s(remote.one_way)},
                           {"round_trip_half", delay_stats_s(remote.rtt_half)}};
  j["log"] = {{"file", std::string(role) + ".csv"},
              {"rows", log->rows_written()},
              {"dropped_rows", log->rows_dropped()}};
  const std::string json_path = o.out_dir + "/" + role + ".json";
  std::ofstream out(json_path);
  out << j.dump(2) << "\n";
  out.close();
  const bool ok = log_ok && static_cast<bool>(out);
  if (!log_ok) std::cerr << program << ": " << log->error() << "\n";
  if (!out) std::cerr << program << ": cannot write " << json_path << "\n";
  if (log->rows_dropped() > 0)
    std::cerr << program << ": " << log->rows_dropped() << " log rows dropped (writer too slow)\n";
  if (diverged)
    std::cerr << program << ": the plant diverged at t = " << static_cast<double>(k) * h << " s\n";
  report_wire_version(program, protocol);
  if (no_peer)
    std::cerr << program << ": never heard from the " << (is_leader ? "follower" : "leader")
              << " (nothing on " << in_topic << " passed the checks); held since t = "
              << remote_profile->upper_bound() + s.runtime.watchdog_timeout << " s\n";
  if (expired)
    std::cerr << program << ": the " << (is_leader ? "follower" : "leader")
              << " was lost when the DDS Security credentials expired (" << o.credentials_file
              << ", t = " << expired_at << " s; last heard at t = " << last_heard
              << " s): the plugins ended the matches; renew them (teleop pki renew) and start "
                 "again\n";
  if (duplicate)
    std::cerr << program << ": a second " << (is_leader ? "follower" : "leader")
              << " is publishing for pair " << o.pair << " (" << protocol.duplicate_episodes()
              << " episode(s); held in safe-hold while both were alive)\n";
  if (!o.quiet)
    std::fprintf(stderr,
                 "%s: %s after %ld ticks; jitter p99 %.1f us, overruns %llu, rejected %llu, "
                 "lost %llu, safe-holds %llu; wrote %s and %s\n",
                 program.c_str(), interrupted ? "stopped" : "done", k - k0 + 1,
                 wake_late.percentile(0.99), static_cast<unsigned long long>(overruns),
                 static_cast<unsigned long long>(protocol.rejected()),
                 static_cast<unsigned long long>(protocol.lost()),
                 static_cast<unsigned long long>(protocol.safe_hold_entries()), csv_path.c_str(),
                 json_path.c_str());
  return ok && !diverged && !no_peer && !duplicate && !expired ? kExitOk : kExitFailure;
}

int endpoint_main(int argc, char** argv, control::Role role) {
  const bool is_leader = role == Role::kLeader;
  const std::string program = is_leader ? "teleop-leader" : "teleop-follower";
  CLI::App app(is_leader ? "teleop-leader: the simulated haptic device, operator model and leader "
                           "controller at 1/h Hz over DDS"
                         : "teleop-follower: the simulated robot, environment, force sensor and "
                           "follower controller at 1/h Hz over DDS",
               program);
  ProgramOptions po;
  add_program_options(app, po, false);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitUsage;
  }
  const std::atomic<bool>& stop = install_stop_signals();
  config::Scenario s;
  if (!load_program_scenario(program.c_str(), po, s)) return kExitUsage;
  if (!check_transport(program.c_str(), po.transport)) return kExitUsage;
  const std::uint32_t pair = po.pairs.front();
  const std::string pki = security_dir(po.security, s.security.dir);
  const std::string identity =
      is_leader ? security::leader_identity(pair) : security::follower_identity(pair);
  security::Expiry expiry;
  std::shared_ptr<transport::Bus> bus = make_program_bus(
      program.c_str(), po.transport, pki, po.domain, s.runtime.history_depth, identity,
      is_leader ? security::leader_access(pair) : security::follower_access(pair),
      run_end_s(po.start_at_ns, po.duration), &expiry);
  if (!bus) return kExitDds;
  EndpointRunOptions o;
  if (!pki.empty()) o.security_identity = identity;
  // Cyclone DDS 0.10 ends the matches when credentials expire; Fast DDS 2.9 checks them only
  // in the handshake and keeps the matches (both measured, docs/security.md, "Lifetime and
  // rotation"): there a loss after the expiry has another cause.
  if (po.transport == transport::kCycloneDds) {
    o.credentials_not_after_s = expiry.not_after_s;
    o.credentials_file = expiry.file;
  }
  o.role = role;
  o.pair = po.pairs.front();
  o.start_at_ns = po.start_at_ns;
  o.duration = po.duration;
  o.out_dir = po.out;
  o.match_timeout = po.match_timeout;
  o.quiet = po.quiet;
  o.rt_priority = po.rt_priority;
  o.rx_priority = receive_priority(po.rt_priority, po.rx_priority);
  o.spin_us = po.spin_us;
  o.transport = po.transport;
  try {
    return run_endpoint(s, o, bus, stop);
  } catch (const std::exception& e) {
    std::cerr << program << ": " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace teleop::runtime
