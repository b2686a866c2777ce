// teleop-channel's run time: the emulated network between teleop-leader and
// teleop-follower (docs/system.md, "Processes" and "The channel"; docs/channel.md) over
// ChannelCore: it reads the two state topics, lets the core apply loss,
// duplication and the release rule r − d(r) = a, and republishes every sample unchanged
// on the matching …/delayed topic at its release time.
//
// Threads: Cyclone's receive thread(s) call offer() from the reader handlers; one release
// thread sleeps until the next release on an absolute CLOCK_MONOTONIC deadline and
// publishes; the main thread publishes stats and status at 10 Hz, writes channel.csv and
// the progress line, and decides when the run is over. One mutex guards the core.

#include "teleop/runtime/channel_runner.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <iostream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "program_options.hpp"
#include "run_main.hpp"
#include "teleop/config/scenario.hpp"
#include "teleop/runtime/channel_core.hpp"
#include "teleop/runtime/program.hpp"
#include "teleop/runtime/program_bus.hpp"
#include "teleop/transport/dds_state_link.hpp"
#include "teleop/transport/transport.hpp"
#include "teleop/transport/transport_factory.hpp"
#include "teleop/util/error.hpp"

namespace teleop::runtime {
namespace {

constexpr const char* kProgram = "teleop-channel";
constexpr std::int64_t kReportPeriodNs = 100'000'000;  // stats and status at 10 Hz
// After the last sample's release: its transit to the channel (loopback: well below 1 ms)
// and the endpoints' own start skew without --start-at.
constexpr std::int64_t kEndMarginNs = 100'000'000;
// A release published more than this after its time counts as an overrun in the status.
constexpr std::int64_t kOverrunNs = 1'000'000;

// What the three kinds of threads share.
struct Relay {
  std::mutex mu;
  // Taken before mu is released by whoever popped an entry, held while publishing it:
  // entries go out in the order they were popped even though two threads publish (the
  // release thread, and the receive thread for samples already due on arrival).
  std::mutex publish_mu;
  std::condition_variable cv;
  std::unique_ptr<ChannelCore> core;  // guarded by mu
  bool stop = false;                           // guarded by mu
  std::uint64_t overruns = 0;                  // guarded by mu
  std::uint64_t publish_failures = 0;          // guarded by mu: releases the middleware refused
  std::int64_t t0_mono_ns = 0;                 // immutable once the threads run
  int rt_priority = 0;                         // of the release thread (--rt-priority)
  std::int64_t spin_ns = 0;                    // --spin-us: busy-wait the last part
  bool quiet = false;
  RealtimeStatus realtime;  // written by the release thread at its start, read after join
};

std::chrono::steady_clock::time_point steady_at(std::int64_t monotonic_ns) {
  // libstdc++'s steady_clock is CLOCK_MONOTONIC, and its wait_until on a condition
  // variable is pthread_cond_clockwait(CLOCK_MONOTONIC): an absolute deadline.
  return std::chrono::steady_clock::time_point(std::chrono::nanoseconds(monotonic_ns));
}

// The release thread: sleeps until the earliest release (absolute deadline, re-armed when
// an earlier one arrives), publishes the sample unchanged and records how late it was.
// writers[pair_index * 2 + direction]: one per pair and direction, in the pair's partition.
using Writers = std::vector<std::unique_ptr<transport::StateWriter>>;
transport::StateWriter& writer_of(const Writers& w, const Released& r) {
  return *w[r.pair_index * kDirections + index_of(r.direction)];
}

// Publishes an entry just popped under `lock` (relay.mu): the publish mutex is taken
// before mu is dropped, so entries go out in popping order whichever thread popped them,
// and the receive threads never wait for a DDS write; then the release error is recorded
// under mu again.
void publish_popped(Relay& relay, std::unique_lock<std::mutex>& lock, const Writers& writers,
                    const Released& rel) {
  std::unique_lock<std::mutex> publishing(relay.publish_mu);
  lock.unlock();
  const std::int64_t published = monotonic_ns();
  const bool sent = writer_of(writers, rel).publish(rel.sample);
  publishing.unlock();
  lock.lock();
  if (!sent) ++relay.publish_failures;
  const std::int64_t error = published - (relay.t0_mono_ns + rel.release_ns);
  relay.core->record_release_error(rel, error);
  if (error > kOverrunNs) ++relay.overruns;
}

void release_loop(Relay& relay, const Writers& writers) {
  // The default 50 µs timer slack would be added to every release error; SCHED_FIFO keeps
  // the other processes' work from delaying a release.
  relay.realtime = enter_realtime(kProgram, relay.rt_priority, relay.quiet);
  Released rel;  // one slot, reused: nothing allocates below
  std::unique_lock<std::mutex> lock(relay.mu);
  while (!relay.stop) {
    std::int64_t next_ns = 0;
    if (!relay.core->next_release(next_ns)) {
      relay.cv.wait(lock);  // offer() of a first sample, or stop
      continue;
    }
    const std::int64_t deadline = relay.t0_mono_ns + next_ns;
    const std::int64_t now = monotonic_ns();
    if (now < deadline - relay.spin_ns) {
      // Woken early by an earlier sample, by stop or spuriously: re-evaluate.
      relay.cv.wait_until(lock, steady_at(deadline - relay.spin_ns));
      continue;
    }
    if (now < deadline) {
      // --spin-us: the last stretch busy-waiting, unlocked so samples keep arriving; then
      // re-evaluate (an earlier release may have come in meanwhile).
      lock.unlock();
      while (monotonic_ns() < deadline) {
      }
      lock.lock();
      continue;
    }
    if (!relay.core->pop_due(monotonic_ns() - relay.t0_mono_ns, rel)) continue;
    publish_popped(relay, lock, writers, rel);
  }
}

nlohmann::json direction_json(const StreamCounters& c,
                              const ReleaseErrorHistogram& h) {
  nlohmann::json j;
  j["received"] = c.received;
  j["forwarded"] = c.forwarded;
  j["dropped"] = c.dropped;
  j["duplicated"] = c.duplicated;
  j["lost"] = c.lost;
  j["overflow"] = c.overflow;
  j["out_of_bounds"] = c.out_of_bounds;
  j["upstream_lost"] = c.upstream_lost;
  j["fallbacks"] = c.fallbacks;
  j["queue_depth"] = c.queued;
  j["release_error_us"] = {{"p50", h.percentile_us(0.50)},
                           {"p99", h.percentile_us(0.99)},
                           {"max", h.max_us()},
                           {"count", h.count()}};
  return j;
}

std::string topic_hint(const char* topic, const char* program, int domain) {
  return std::string(topic) + " (is " + program + " running on domain " + std::to_string(domain) +
         " with a matching CYCLONEDDS_URI / TELEOP_FASTDDS_PROFILES?)";
}

// What the transport dropped before any check, over all the channel's state readers
// (channel.json, docs/channel.md): a sequence over its IDL bound (Fast DDS), a key of no pair
// of this channel, a reader at its resource limits (docs/transport.md, "Floods").
nlohmann::json transport_drops_json(
    std::initializer_list<const std::vector<std::unique_ptr<transport::Subscription>>*> readers) {
  std::uint64_t over_bound = 0, foreign_key = 0, over_limits = 0;
  for (const auto* v : readers)
    for (const auto& r : *v) {
      over_bound += r->malformed();
      foreign_key += r->foreign_keys();
      over_limits += r->over_limits();
    }
  return {{"rejected_over_bound", over_bound},
          {"rejected_foreign_key", foreign_key},
          {"rejected_resource_limits", over_limits}};
}

// --- The parts: built once, before the loop ---------------------------------------------

// channel.csv, opened (with its header) before any DDS entity exists.
class ChannelCsv {
 public:
  explicit ChannelCsv(std::string path) : path_(std::move(path)), csv_(path_) {
    if (csv_)
      csv_ << "t,pair,direction,received,forwarded,dropped,duplicated,queue_depth,"
              "applied_delay_s,release_error_p50_us,release_error_p99_us,release_error_max_us\n";
  }
  bool ok() const { return static_cast<bool>(csv_); }
  const std::string& path() const { return path_; }
  // One row per pair and direction at run time t (docs/channel.md, "Outputs").
  void write(double t, const std::vector<transport::ChannelStatsReport>& reports) {
    char line[256];
    for (const auto& r : reports) {
      std::snprintf(line, sizeof line, "%.3f,%u,%s,%llu,%llu,%llu,%llu,%u,%.9f,%.3f,%.3f,%.3f\n", t,
                    r.pair, direction_name(static_cast<Direction>(r.direction)),
                    static_cast<unsigned long long>(r.received),
                    static_cast<unsigned long long>(r.forwarded),
                    static_cast<unsigned long long>(r.dropped),
                    static_cast<unsigned long long>(r.duplicated), r.queue_depth, r.applied_delay_s,
                    r.release_error_p50_us, r.release_error_p99_us, r.release_error_max_us);
      csv_ << line;
    }
  }
  bool flush() {
    csv_.flush();
    return ok();
  }

 private:
  std::string path_;
  std::ofstream csv_;
};

// What exists before any DDS entity: the core of every relayed pair (in the relay, with the
// run time origin) and channel.csv.
struct ChannelParts {
  Relay relay;
  std::unique_ptr<ChannelCsv> csv;
};

// The core of every relayed pair (one scenario for all, or one per pair with --pair-set)
// and the run time origin: --start-at, or now (the channel's start, before DDS). Throws
// InputError for a setup the core refuses (exit 2), RunError when channel.csv cannot be
// written (exit 1).
void build_parts(const ProgramOptions& o, const ChannelConfig& c, ChannelParts& parts) {
  Relay& relay = parts.relay;
  const std::int64_t t0_real = o.start_at_ns > 0 ? o.start_at_ns : realtime_ns();
  relay.t0_mono_ns = monotonic_from_realtime(t0_real);
  relay.rt_priority = o.rt_priority;
  relay.spin_ns = std::int64_t{o.spin_us} * 1000;
  relay.quiet = o.quiet;
  relay.core = std::make_unique<ChannelCore>(
      c.pair_scenarios.empty() ? make_channel_setup(c.scenario, o.pairs, t0_real)
                               : make_channel_setup(c.pair_scenarios, o.pairs, t0_real));
  parts.csv = std::make_unique<ChannelCsv>(o.out + "/channel.csv");
  if (!parts.csv->ok()) throw RunError("cannot write " + parts.csv->path());
}

// Joined on every way out, exceptions included.
struct ReleaseThread {
  Relay& relay;
  std::thread thread;
  void stop() {
    {
      std::lock_guard<std::mutex> lock(relay.mu);
      relay.stop = true;
    }
    relay.cv.notify_all();
    if (thread.joinable()) thread.join();
  }
  ~ReleaseThread() { stop(); }
};

// The receive path: runs on the transport's receive thread, a lock and a heap push, no
// allocation.
//
// A sample whose release time has already come when it arrives (zero or tiny delays)
// is published right here instead of waking the release thread: one thread wake-up
// less on the path, as in a real network. Everything else is the release thread's.
transport::StateHandler receive_handler(Relay& relay, const Writers& writers, Direction d) {
  return [&relay, &writers, d](const transport::WireState& s) {
    const std::int64_t arrival = s.t_receive_ns != 0 ? s.t_receive_ns : realtime_ns();
    thread_local Released rel;  // one per receive thread, reused
    std::unique_lock<std::mutex> lock(relay.mu);
    const bool wake = relay.core->offer(d, s, arrival).earlier_head;
    while (relay.core->pop_due(monotonic_ns() - relay.t0_mono_ns, rel)) {
      publish_popped(relay, lock, writers, rel);
    }
    std::int64_t head = 0;
    const bool notify = wake && relay.core->next_release(head);  // nothing left: no wake-up
    lock.unlock();
    if (notify) relay.cv.notify_one();
  };
}

using Readers = std::vector<std::unique_ptr<transport::Subscription>>;

// The relay on DDS: one writer per pair and direction in the pair's partition (first, so
// the endpoints can match them while the rest is set up), the release thread that publishes
// on them, then one reader per pair and direction feeding the core. Throws DdsError.
// Destroyed readers first, then the release thread (joined), then the writers.
class ChannelLink {
 public:
  ChannelLink(transport::Bus& bus, const std::vector<std::uint32_t>& pairs, Relay& relay)
      : writers_(make_writers(bus, pairs)),
        releaser_{relay, std::thread(release_loop, std::ref(relay), std::cref(writers_))} {
    for (const std::uint32_t pair : pairs) {
      const std::string part = transport::pair_partition(pair);
      leader_in_.push_back(
          bus.pair_state_reader(transport::kLeaderStateTopic, part, pair,
                                receive_handler(relay, writers_, Direction::kForward)));
      follower_in_.push_back(
          bus.pair_state_reader(transport::kFollowerStateTopic, part, pair,
                                receive_handler(relay, writers_, Direction::kBackward)));
    }
  }
  ChannelLink(const ChannelLink&) = delete;
  ChannelLink& operator=(const ChannelLink&) = delete;

  // Some leader, some follower (of any relayed pair) matched.
  bool leader_matched() const { return any_matched(leader_in_); }
  bool follower_matched() const { return any_matched(follower_in_); }

  // No new samples, then no new releases. Returns what the transport dropped
  // (transport_drops_json), read before the readers go.
  nlohmann::json stop() {
    nlohmann::json drops = transport_drops_json({&leader_in_, &follower_in_});
    leader_in_.clear();
    follower_in_.clear();
    releaser_.stop();
    return drops;
  }

 private:
  static Writers make_writers(transport::Bus& bus, const std::vector<std::uint32_t>& pairs) {
    Writers w;  // [pair index * 2 + direction]
    for (const std::uint32_t pair : pairs) {
      const std::string part = transport::pair_partition(pair);
      w.push_back(bus.state_writer(transport::kLeaderDelayedTopic, part));    // forward
      w.push_back(bus.state_writer(transport::kFollowerDelayedTopic, part));  // backward
    }
    return w;
  }
  static bool any_matched(const Readers& v) {
    return std::any_of(v.begin(), v.end(), [](const auto& r) { return r->matched() > 0; });
  }

  Writers writers_;
  ReleaseThread releaser_;
  Readers leader_in_, follower_in_;
};

// What the channel says on DDS: its status every tick and, once matched, one stats report
// per pair and direction; counts the reports the middleware refused. Throws DdsError.
class ChannelReporter {
 public:
  explicit ChannelReporter(transport::Bus& bus)
      : stats_(bus.stats_writer()), status_(bus.status_writer()) {}
  void publish(const transport::StatusReport& status,
               const std::vector<transport::ChannelStatsReport>& reports, bool matched) {
    if (!status_->publish(status)) ++failures_;
    if (matched)
      for (const auto& r : reports)
        if (!stats_->publish(r)) ++failures_;
  }
  void publish_stopped(std::uint32_t pair, double run_time_s) {
    transport::StatusReport status;
    status.role = "channel";
    status.pair = pair;
    status.mode = transport::kWireStopped;
    status.run_time_s = run_time_s;
    if (!status_->publish(status)) ++failures_;
  }
  std::uint64_t failures() const { return failures_; }

 private:
  std::unique_ptr<transport::StatsWriter> stats_;
  std::unique_ptr<transport::StatusWriter> status_;
  std::uint64_t failures_ = 0;  // status and stats reports the middleware refused
};

// --- The loop: 10 Hz on absolute deadlines ----------------------------------------------

struct ChannelRun {
  const ProgramOptions& o;
  const config::Scenario& sc;
  Relay& relay;
  ChannelLink& link;
  ChannelReporter& reporter;
  ChannelCsv& csv;
};

struct LoopState {
  std::uint64_t tick = 0;
  bool matched = false;
  int rx_promoted = 0;  // receive threads made SCHED_FIFO (after the match)
  std::int64_t end_mono = INT64_MAX;
  bool by_signal = false;
  std::string no_peer;       // why no peer matched by --match-timeout ("" = they did)
  std::int64_t stopped = 0;  // CLOCK_MONOTONIC ns at the stop
};

std::string no_peer_message(const ProgramOptions& o, bool leader, bool follower) {
  std::ostringstream m;
  m << "no DDS peer: no writer matched within " << o.match_timeout << " s on ";
  if (!leader) m << topic_hint(transport::kLeaderStateTopic, "teleop-leader", o.domain);
  if (!leader && !follower) m << " nor on ";
  if (!follower) m << topic_hint(transport::kFollowerStateTopic, "teleop-follower", o.domain);
  return m.str();
}

// The match wait, one tick of it. On the match, the end of the run is set; false: no peer
// by the deadline (exit 3).
bool wait_for_peers(const ChannelRun& run, std::int64_t now, std::int64_t match_deadline,
                    LoopState& st) {
  const ProgramOptions& o = run.o;
  const bool l = run.link.leader_matched(), f = run.link.follower_matched();
  if (!(l && f)) {
    if (now < match_deadline) return true;
    st.no_peer = no_peer_message(o, l, f);
    return false;
  }
  st.matched = true;
  // The transport's receive threads run the receive path, including the fast-path publish:
  // real-time, at the release thread's priority by default (--rx-priority), so that the
  // endpoints' real-time loops cannot starve them, nor they the loops (docs/channel.md,
  // "Threads"). Only now: they name themselves after they start, and discovery has
  // certainly run through them by the time of a match.
  st.rx_promoted = promote_dds_receive_threads(
      kProgram, receive_priority(o.rt_priority, o.rx_priority), o.quiet);
  // Without --start-at the endpoints start when they are matched, i.e. about now.
  const ChannelCore& core = *run.relay.core;
  const double max_bound =
      std::max(core.upper_bound(Direction::kForward), core.upper_bound(Direction::kBackward));
  const std::int64_t tail_ns = static_cast<std::int64_t>(max_bound * 1e9) + kEndMarginNs;
  const std::int64_t start =
      o.start_at_ns > 0 ? run.relay.t0_mono_ns : std::max(now, run.relay.t0_mono_ns);
  st.end_mono = start + static_cast<std::int64_t>(o.duration * 1e9) + tail_ns;
  if (!o.quiet) std::cerr << kProgram << ": leader and follower matched\n";
  return true;
}

// The core's reports of every pair and direction, and its status, at run time t.
transport::StatusReport take_reports(const ChannelRun& run, const LoopState& st, double t,
                                     std::vector<transport::ChannelStatsReport>& reports) {
  const ChannelCore& core = *run.relay.core;
  transport::StatusReport status;
  {
    std::lock_guard<std::mutex> lock(run.relay.mu);
    for (std::size_t p = 0; p < core.pairs().size(); ++p)
      for (std::size_t d = 0; d < kDirections; ++d)
        reports[p * kDirections + d] = core.report(p, static_cast<Direction>(d));
    status.overruns = run.relay.overruns;
    status.rejected = core.ignored();  // samples of pairs this channel does not relay
  }
  status.role = "channel";
  status.pair = core.pairs().front();
  status.mode = st.matched ? transport::kWireEngaged : transport::kWireStarting;
  status.run_time_s = t;
  status.measured_delay_s = reports[0].applied_delay_s;  // first pair, forward
  status.ticks = st.tick;
  for (const auto& r : reports) status.samples_received += r.received;
  return status;
}

void print_progress(double t, const std::vector<transport::ChannelStatsReport>& reports,
                    bool matched) {
  std::uint64_t v[2][4] = {};
  for (const auto& r : reports) {
    v[r.direction][0] += r.received;
    v[r.direction][1] += r.forwarded;
    v[r.direction][2] += r.dropped;
    v[r.direction][3] += r.queue_depth;
  }
  std::fprintf(stderr,
               "%s: t=%.1f s  fwd rx %llu fw %llu drop %llu q %llu  |  bwd rx %llu fw %llu "
               "drop %llu q %llu%s\n",
               kProgram, t, static_cast<unsigned long long>(v[0][0]),
               static_cast<unsigned long long>(v[0][1]), static_cast<unsigned long long>(v[0][2]),
               static_cast<unsigned long long>(v[0][3]), static_cast<unsigned long long>(v[1][0]),
               static_cast<unsigned long long>(v[1][1]), static_cast<unsigned long long>(v[1][2]),
               static_cast<unsigned long long>(v[1][3]), matched ? "" : "  (waiting for peers)");
}

// Until the run's end, a signal, or no peer by --match-timeout: each tick the match wait,
// then status and stats on DDS, channel.csv and the progress line.
LoopState run_loop(const ChannelRun& run, const std::atomic<bool>& stop_signal) {
  std::vector<transport::ChannelStatsReport> reports(run.relay.core->pairs().size() * kDirections);
  const std::int64_t loop_start = monotonic_ns();
  const std::int64_t match_deadline =
      loop_start + static_cast<std::int64_t>(run.o.match_timeout * 1e9);
  LoopState st;
  for (;; ++st.tick) {
    sleep_until_monotonic(loop_start + static_cast<std::int64_t>(st.tick) * kReportPeriodNs,
                          &stop_signal);
    const std::int64_t now = monotonic_ns();
    if (stop_signal.load()) {
      st.by_signal = true;
      break;
    }
    if (!st.matched && !wait_for_peers(run, now, match_deadline, st)) break;
    const double t = static_cast<double>(now - run.relay.t0_mono_ns) * 1e-9;
    run.reporter.publish(take_reports(run, st, t, reports), reports, st.matched);
    if (st.matched) run.csv.write(t, reports);
    if (!run.o.quiet && st.tick % 10 == 0) print_progress(t, reports, st.matched);
    if (now >= st.end_mono) break;
  }
  st.stopped = monotonic_ns();
  return st;
}

// --- The summary: channel.json and the last line ----------------------------------------

nlohmann::json summary_json(const ChannelRun& run, const LoopState& st) {
  const ProgramOptions& o = run.o;
  const ChannelCore& core = *run.relay.core;
  nlohmann::json j;
  j["role"] = "channel";
  j["transport"] = o.transport;
  j["transport_config"] = transport::transport_config(o.transport);
  j["security"] = security_json(security_dir(o.security, run.sc.security.dir).empty()
                                    ? std::string()
                                    : std::string(security::kChannelIdentity));
  j["pairs"] = core.pairs();
  j["duration_s"] = static_cast<double>(st.stopped - run.relay.t0_mono_ns) * 1e-9;
  j["requested_duration_s"] = o.duration;
  j["stopped_by"] = st.by_signal ? "signal" : "duration";
  j["domain"] = o.domain;
  j["start_at_ns"] = core.t0_realtime_ns();
  j["clock_sync"] = run.sc.runtime.clock_sync ? "synchronized" : "none";
  j["ignored_other_pairs"] = core.ignored();
  j["overruns"] = run.relay.overruns;
  j["publish_failures"] = run.relay.publish_failures;
  j["report_failures"] = run.reporter.failures();
  // What the release thread obtained (joined by now), and the receive threads.
  RealtimeStatus rt = run.relay.realtime;
  rt.receive_threads_promoted =
      receive_priority(o.rt_priority, o.rx_priority) > 0 ? st.rx_promoted : -1;
  j["realtime"] = realtime_json(rt);
  for (Direction d : {Direction::kForward, Direction::kBackward}) {
    nlohmann::json dj = direction_json(core.totals(d), core.total_release_errors(d));
    dj["upper_bound_s"] = core.upper_bound(d);
    dj["capacity"] = core.capacity(d);
    j[direction_name(d)] = dj;
  }
  for (std::size_t p = 0; p < core.pairs().size(); ++p) {
    nlohmann::json pj;
    for (Direction d : {Direction::kForward, Direction::kBackward})
      pj[direction_name(d)] = direction_json(core.counters(p, d), core.release_errors(p, d));
    j["per_pair"][std::to_string(core.pairs()[p])] = pj;
  }
  return j;
}

// Writes channel.json (with the transport's drops) and flushes channel.csv; RunError if it
// cannot (exit 1).
int write_summary(const ChannelRun& run, const LoopState& st, const nlohmann::json& drops) {
  nlohmann::json j = summary_json(run, st);
  j.update(drops);
  const std::string json_path = run.o.out + "/channel.json";
  std::ofstream out(json_path);
  out << j.dump(2) << "\n";
  const bool csv_ok = run.csv.flush();
  if (!out || !csv_ok) throw RunError("cannot write " + (out ? run.csv.path() : json_path));
  if (run.reporter.failures() > 0)
    std::cerr << kProgram << ": " << run.reporter.failures()
              << " status/stats report(s) refused by DDS\n";
  if (!run.o.quiet) {
    const ChannelCore& core = *run.relay.core;
    const auto f = core.totals(Direction::kForward), b = core.totals(Direction::kBackward);
    std::cerr << kProgram << ": done after " << j["duration_s"].get<double>() << " s: forward "
              << f.forwarded << "/" << f.received << " forwarded, backward " << b.forwarded << "/"
              << b.received << "; wrote " << json_path << "\n";
  }
  return kExitOk;
}

void print_start(const ProgramOptions& o, const config::Scenario& sc, const ChannelCore& core) {
  std::cerr << kProgram << ": " << o.transport << ", domain " << o.domain << ", "
            << core.pairs().size() << " pair(s), forward " << sc.forward.type << " (max "
            << core.upper_bound(Direction::kForward) << " s, loss " << sc.forward.loss.model
            << "), backward " << sc.backward.type << " (max "
            << core.upper_bound(Direction::kBackward) << " s, loss " << sc.backward.loss.model
            << "), clock_sync " << (sc.runtime.clock_sync ? "synchronized" : "none") << "\n";
}

// The DDS parts over the prepared ones, the loop, the summary. Returns the exit code.
int run_channel(const ProgramOptions& o, const config::Scenario& sc, ChannelParts& parts,
                transport::Bus& bus, const std::atomic<bool>& stop_signal) {
  // A writer or reader DDS refuses: transport::DdsError (exit 3).
  const auto reporter = std::make_unique<ChannelReporter>(bus);
  const auto link = std::make_unique<ChannelLink>(bus, o.pairs, parts.relay);
  if (!o.quiet) print_start(o, sc, *parts.relay.core);
  const ChannelRun run{o, sc, parts.relay, *link, *reporter, *parts.csv};
  const LoopState st = run_loop(run, stop_signal);
  const nlohmann::json drops = link->stop();
  if (!st.no_peer.empty()) throw transport::DdsError(st.no_peer);
  reporter->publish_stopped(parts.relay.core->pairs().front(),
                            static_cast<double>(st.stopped - parts.relay.t0_mono_ns) * 1e-9);
  return write_summary(run, st, drops);
}

// Everything from files and the parts that need no DDS first: a bad scenario, --pair-set or
// plugin is refused before any participant exists. Then the participant, the run.
int run_program(ProgramOptions& o) {
  ChannelConfig cfg;
  load_channel_config(o, cfg);
  check_transport(kProgram, o.transport);
  ChannelParts parts;
  build_parts(o, cfg, parts);
  const config::Scenario& sc = cfg.scenario;
  const std::atomic<bool>& stop = install_stop_signals();
  // One identity, "channel", serves every pair on its command line (docs/security.md).
  const std::unique_ptr<transport::Bus> bus =
      make_program_bus(kProgram, o.transport, security_dir(o.security, sc.security.dir), o.domain,
                       sc.runtime.history_depth, security::kChannelIdentity,
                       security::channel_access(o.pairs), run_end_s(o.start_at_ns, o.duration));
  return run_channel(o, sc, parts, *bus, stop);
}

constexpr const char* kDescription =
    "teleop-channel - the emulated network between teleop-leader and teleop-follower.\n"
    "Relays teleop/leader/state -> teleop/leader/state/delayed and teleop/follower/state -> "
    "teleop/follower/state/delayed with the scenario's delay profiles (r - d(r) = a), loss "
    "and duplication; reports on teleop/channel/stats. Needs CYCLONEDDS_URI (--transport "
    "cyclonedds) or TELEOP_FASTDDS_PROFILES (--transport fastdds).";

}  // namespace

void load_channel_config(ProgramOptions& o, ChannelConfig& c) {
  // The plugins, --cpus and --out too (set_up_program).
  set_up_program(o, c.scenario);
  c.pair_scenarios.clear();
  if (o.pair_sets.empty()) return;
  // The plugins are loaded (above, once): load_pair_scenarios would load them again.
  ProgramOptions loaded = o;
  loaded.plugins.clear();
  c.pair_scenarios = load_pair_scenarios(loaded);
}

int channel_main(int argc, char** argv) {
  auto o = std::make_shared<ProgramOptions>();
  return run_main(kProgram, argc, argv, kDescription, [o](CLI::App& app) -> Action {
    add_program_options(app, *o, /*multi_pair=*/true);
    return [o] { return run_program(*o); };
  });
}

}  // namespace teleop::runtime
