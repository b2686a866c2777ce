#include "teleop/mcap/mcap_run_logs.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "teleop/mcap/cdr_reader.hpp"
#include "teleop/mcap/mcap_writer.hpp"
#include "teleop/sim/endpoint.hpp"
#include "teleop/sim/energy_monitor.hpp"
#include "teleop/util/file_input.hpp"

namespace teleop::mcap {
namespace {

constexpr const char* kStateSchema = "teleop_msgs/msg/StateSample";
constexpr const char* kStatusSchema = "teleop_msgs/msg/ProcessStatus";
constexpr const char* kStatsSchema = "teleop_msgs/msg/ChannelStats";
constexpr std::uint8_t kStopped = 3;  // transport::kWireStopped: the sample after the last tick

std::string cdr_error(const CdrReader& c) {
  return "byte " + std::to_string(c.error_at()) + ": expected " + c.error();
}

bool finish(const CdrReader& c, std::string& error) {
  if (c.done()) return true;
  error = c.ok() ? "byte " + std::to_string(c.position()) + ": expected the end of the message"
                 : cdr_error(c);
  return false;
}

bool decode_status(const std::uint8_t* d, std::size_t n, StatusMessage& m, std::string& error) {
  CdrReader c(d, n);
  c.string(m.role, 16, "ProcessStatus.role (string<=16)");
  m.pair = c.u32("ProcessStatus.pair");
  c.u8("ProcessStatus.mode");
  for (const char* f : {"ProcessStatus.run_time_s", "ProcessStatus.coupling",
                        "ProcessStatus.measured_delay_s", "ProcessStatus.tracking_error"})
    c.f64(f);
  m.ticks = c.u64("ProcessStatus.ticks");
  m.overruns = c.u64("ProcessStatus.overruns");
  m.rejected = c.u64("ProcessStatus.rejected");
  m.samples_received = c.u64("ProcessStatus.samples_received");
  m.safe_hold_entries = c.u64("ProcessStatus.safe_hold_entries");
  m.lost = c.u64("ProcessStatus.lost");
  m.fault = c.u8("ProcessStatus.fault");
  return finish(c, error);
}

bool decode_stats(const std::uint8_t* d, std::size_t n, StatsMessage& m, std::string& error) {
  CdrReader c(d, n);
  m.pair = c.u32("ChannelStats.pair");
  m.direction = c.u8("ChannelStats.direction");
  m.received = c.u64("ChannelStats.received");
  m.forwarded = c.u64("ChannelStats.forwarded");
  m.dropped = c.u64("ChannelStats.dropped");
  m.duplicated = c.u64("ChannelStats.duplicated");
  m.upstream_lost = c.u64("ChannelStats.upstream_lost");
  c.u32("ChannelStats.queue_depth");
  c.f64("ChannelStats.applied_delay_s");
  m.release_error_p50_us = c.f64("ChannelStats.release_error_p50_us");
  m.release_error_p99_us = c.f64("ChannelStats.release_error_p99_us");
  m.release_error_max_us = c.f64("ChannelStats.release_error_max_us");
  return finish(c, error);
}

TickSample compact(const StateMessage& s) {
  TickSample t;
  t.mode = s.mode;
  t.t_send_ns = s.t_send_ns;
  t.echo_seq = s.echo_seq;
  t.echo_t_send_ns = s.echo_t_send_ns;
  t.echo_hold_ns = s.echo_hold_ns;
  t.joints = static_cast<std::uint32_t>(s.joints);
  t.values.reserve(3 * s.joints + s.forces);
  for (const double* v : {s.q, s.qd, s.tau}) t.values.insert(t.values.end(), v, v + s.joints);
  t.values.insert(t.values.end(), s.force, s.force + s.forces);
  return t;
}

// Which state topic a channel is: 0 leader, 1 follower, 2 leader delayed, 3 follower
// delayed; -1 for another. The pair from the partition "teleop-pair-P".
struct StateChannel {
  int kind = -1;
  long pair = -1;
};

std::string metadata(const ChannelRecord& c, const char* key) {
  for (const auto& [k, v] : c.metadata)
    if (k == key) return v;
  return {};
}

StateChannel classify(const ChannelRecord& c) {
  StateChannel sc;
  const std::string topic = metadata(c, "dds_topic"), part = metadata(c, "dds_partition");
  const char* kinds[] = {"teleop/leader/state", "teleop/follower/state",
                         "teleop/leader/state/delayed", "teleop/follower/state/delayed"};
  for (int i = 0; i < 4; ++i)
    if (topic == kinds[i]) sc.kind = i;
  const std::string prefix = "teleop-pair-";
  if (part.rfind(prefix, 0) != 0 || part.size() == prefix.size() ||
      part.size() > prefix.size() + 9 ||
      part.find_first_not_of("0123456789", prefix.size()) != std::string::npos)
    sc.kind = -1;
  else
    sc.pair = std::stol(part.substr(prefix.size()));
  return sc;
}

// The message callback's state: the pair's samples as they come.
class Collector {
 public:
  Collector(const std::string& path, long pair) : path_(path), want_(pair) {}

  void on_message(const MessageView& m) {
    if (!error_.empty() || m.channel_record == nullptr || m.schema == nullptr ||
        m.channel_record->message_encoding != "cdr")
      return;
    const std::string& schema = m.schema->name;
    std::string why;
    if (schema == kStateSchema) {
      state(m, why);
    } else if (schema == kStatusSchema) {
      StatusMessage s;
      if (decode_status(m.data, m.size, s, why)) statuses_.push_back(std::move(s));
    } else if (schema == kStatsSchema) {
      StatsMessage s;
      if (decode_stats(m.data, m.size, s, why)) stats_.push_back(s);
    }
    if (!why.empty())
      error_ = path_ + ": channel " + m.channel_record->topic + " message " +
               std::to_string(m.sequence) + ": " + why;
  }

  /// Throws McapError for a message that did not decode or a pair that is not there.
  RecordedPair result(std::vector<std::uint32_t>& pairs) {
    if (!error_.empty()) throw McapError(error_);
    pairs.assign(seen_.begin(), seen_.end());
    if (pairs.empty())
      throw McapError(path_ + ": no " + kStateSchema +
                      " messages on teleop/{leader,follower}/state (not a recording of a run)");
    if (want_ < 0 && pairs.size() > 1)
      throw McapError(path_ + ": holds " + std::to_string(pairs.size()) +
                      " pairs; choose one with --pair");
    const long p = want_ < 0 ? static_cast<long>(pairs.front()) : want_;
    if (std::find(pairs.begin(), pairs.end(), p) == pairs.end())
      throw McapError(path_ + ": no state samples of pair " + std::to_string(p));
    RecordedPair out;
    out.pair = static_cast<std::uint32_t>(p);
    for (int side = 0; side < 2; ++side) {
      auto& dst = side == 0 ? out.leader : out.follower;
      dst = std::move(own_[p][side]);
      for (auto& [seq, s] : relayed_[p][side]) dst.emplace(seq, std::move(s));  // gaps only
    }
    for (StatusMessage& s : statuses_)
      if (s.pair == out.pair) out.status[s.role] = std::move(s);
    for (const StatsMessage& s : stats_)
      if (s.pair == out.pair) out.stats[s.direction] = s;
    return out;
  }

 private:
  void state(const MessageView& m, std::string& why) {
    const StateChannel sc = classify(*m.channel_record);
    if (sc.kind < 0) return;
    StateMessage s;
    if (!decode_state_message(m.data, m.size, s, why)) return;
    seen_.push_back(static_cast<std::uint32_t>(sc.pair));
    std::sort(seen_.begin(), seen_.end());
    seen_.erase(std::unique(seen_.begin(), seen_.end()), seen_.end());
    if ((want_ >= 0 && sc.pair != want_) || s.mode == kStopped) return;
    auto& side = (sc.kind < 2 ? own_ : relayed_)[sc.pair][sc.kind % 2];
    side.emplace(s.seq, compact(s));
  }

  std::string path_;
  long want_;
  std::string error_;
  std::vector<std::uint32_t> seen_;
  std::map<long, std::array<std::map<std::int64_t, TickSample>, 2>> own_, relayed_;  // pair, side
  std::vector<StatusMessage> statuses_;
  std::vector<StatsMessage> stats_;
};

}  // namespace

bool decode_state_message(const std::uint8_t* data, std::size_t size, StateMessage& out,
                          std::string& error) {
  CdrReader c(data, size);
  out.pair = c.u32("StateSample.pair");
  out.wire_version = c.u16("StateSample.wire_version");
  if (c.ok() && out.wire_version != kStateWireVersion) {
    // Byte 8: after the encapsulation header and pair.
    error = "byte 8: expected StateSample.wire_version " + std::to_string(kStateWireVersion) +
            ", found " + std::to_string(out.wire_version);
    return false;
  }
  out.role = c.u8("StateSample.role");
  out.session = c.u64("StateSample.session");
  out.seq = c.i64("StateSample.seq");
  out.t_send_ns = c.i64("StateSample.t_send_ns");
  out.echo_seq = c.i64("StateSample.echo_seq");
  out.echo_t_send_ns = c.i64("StateSample.echo_t_send_ns");
  out.echo_hold_ns = c.i64("StateSample.echo_hold_ns");
  out.mode = c.u8("StateSample.mode");
  out.joints = c.f64_sequence(out.q, StateMessage::kMaxJoints, "StateSample.q (float64[<=32])");
  const std::size_t nqd =
      c.f64_sequence(out.qd, StateMessage::kMaxJoints, "StateSample.qd (float64[<=32])");
  const std::size_t ntau =
      c.f64_sequence(out.tau, StateMessage::kMaxJoints, "StateSample.tau (float64[<=32])");
  out.forces =
      c.f64_sequence(out.force, StateMessage::kMaxForce, "StateSample.force (float64[<=6])");
  const std::size_t nwave =
      c.f64_sequence(out.wave, StateMessage::kMaxJoints, "StateSample.wave (float64[<=32])");
  out.energy = c.f64("StateSample.energy");
  if (!finish(c, error)) return false;
  if (nqd != out.joints || ntau != out.joints || nwave != out.joints) {
    error = "q, qd, tau and wave of one length, found " + std::to_string(out.joints) + ", " +
            std::to_string(nqd) + ", " + std::to_string(ntau) + ", " + std::to_string(nwave);
    return false;
  }
  return true;
}

Recording read_recording(const std::uint8_t* data, std::size_t size, const std::string& path,
                         long pair) {
  Collector col(path, pair);
  Recording r;
  r.path = path;
  r.read = read_mcap(data, size, [&](const MessageView& m) { col.on_message(m); });
  if (!r.read.ok()) throw McapError(path + ": " + r.read.error);
  r.pair = col.result(r.pairs);
  return r;
}

Recording read_recording(const std::string& path, long pair) {
  std::string bytes;
  try {
    bytes = util::read_regular_file(path, "recording", util::kMaxLogFileBytes);
  } catch (const std::exception& e) {
    throw McapError(e.what());
  }
  return read_recording(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), path,
                        pair);
}

namespace {

using Samples = std::map<std::int64_t, TickSample>;
const double kNan = std::numeric_limits<double>::quiet_NaN();

// What one side held of the other at one of its ticks: the remote sample its own sample
// echoes (or the remote's configured initial state before the first), and the delay it
// measured on that sample (docs/runtime.md, "Delay measurement"). q == nullptr: the echoed
// sample is not in the recording.
struct Held {
  const double* q = nullptr;
  const double* qd = nullptr;
  double delay = 0.0;
};

// The delay the endpoint measured on the remote sample `r` (seq s.echo_seq) it received at
// s.t_send_ns - s.echo_hold_ns: the expressions of the endpoint's RemoteView::take.
// Times are the file's: a difference wraps instead of overflowing (the same for real ones).
std::int64_t minus(std::int64_t a, std::int64_t b) {
  return static_cast<std::int64_t>(static_cast<std::uint64_t>(a) - static_cast<std::uint64_t>(b));
}

double measured_delay(const TickSample& s, const TickSample* r, bool clock_sync, double last) {
  const std::int64_t t_receive = minus(s.t_send_ns, s.echo_hold_ns);
  if (clock_sync) return static_cast<double>(minus(t_receive, s.echo_t_send_ns)) * 1e-9;
  if (r == nullptr || r->echo_seq < 0 || r->echo_t_send_ns <= 0) return last;
  return 0.5 * static_cast<double>(minus(minus(t_receive, r->echo_t_send_ns), r->echo_hold_ns)) *
         1e-9;
}

// Held views of each of `own`'s ticks; counts the ticks whose echoed sample is missing.
std::map<std::int64_t, Held> held_views(const Samples& own, const Samples& other,
                                        const sim::StateSample& initial, bool clock_sync,
                                        long& unknown, std::int64_t& first_unknown) {
  std::map<std::int64_t, Held> out;
  std::int64_t last_seq = -1;
  double delay = 0.0;
  for (const auto& [k, s] : own) {
    Held h;
    if (s.echo_seq < 0) {
      h.q = initial.q.data();
      h.qd = initial.qd.data();
    } else {
      const auto it = other.find(s.echo_seq);
      const TickSample* r = it == other.end() ? nullptr : &it->second;
      if (r != nullptr) {
        h.q = r->q();
        h.qd = r->qd();
      } else if (unknown++ == 0) {
        first_unknown = k;
      }
      if (s.echo_seq != last_seq) delay = measured_delay(s, r, clock_sync, delay);
      last_seq = s.echo_seq;
    }
    h.delay = delay;
    out.emplace(k, h);
  }
  return out;
}

// The follower's true contact force and the two energies at each of its ticks, as
// teleop-follower computes them (sim::EnergyMonitor, the force of its environment at the
// logged joint state); E(t_k) sums the power of the ticks before k that the recording has.
struct FollowerTick {
  double fe = kNan, e_follower = kNan, e_leader = kNan;
};

std::map<std::int64_t, FollowerTick> follower_ticks(const config::Scenario& s,
                                                    const Samples& follower,
                                                    const std::map<std::int64_t, Held>& held) {
  const auto ep = config::make_endpoint(s, control::Role::kFollower, s.controller_type);
  const env::Environment* wall = ep->environment();
  if (wall == nullptr) throw io::RunLogError("the scenario's follower has no environment");
  sim::EnergyMonitor energy(config::make_robot(s.leader.robot), *wall);
  model::RobotModel& robot = ep->robot();
  const int n = s.dof();
  Eigen::VectorXd qf(n), dqf(n), ql(n), dql(n);
  std::map<std::int64_t, FollowerTick> out;
  for (const auto& [k, f] : follower) {
    qf = Eigen::Map<const Eigen::VectorXd>(f.q(), n);
    dqf = Eigen::Map<const Eigen::VectorXd>(f.qd(), n);
    robot.update(qf, dqf);
    FollowerTick t;
    t.fe = wall->force(robot.ee_position(), robot.ee_velocity());
    const Held& h = held.at(k);
    if (h.q != nullptr) {
      ql = Eigen::Map<const Eigen::VectorXd>(h.q, n);
      dql = Eigen::Map<const Eigen::VectorXd>(h.qd, n);
    } else {
      ql.setConstant(kNan);
      dql.setConstant(kNan);
    }
    energy.observe(robot, qf, dqf, t.fe, ql, dql);
    t.e_follower = energy.e_follower();
    t.e_leader = energy.e_leader();
    energy.advance(s.control_period);
    out.emplace(k, t);
  }
  return out;
}

sim::StateSample initial_sample(const config::Scenario& s, control::Role role) {
  sim::StateSample x;
  x.resize(s.dof());
  config::make_endpoint(s, role, s.controller_type)->measure(0, 0.0, x);
  return x;
}

void check_joints(const Samples& side, const char* role, int dof, const std::string& path) {
  for (const auto& [k, x] : side)
    if (static_cast<int>(x.joints) != dof)
      throw io::RunLogError(path + ": the " + std::string(role) + "'s sample of tick " +
                                 std::to_string(k) + " has " + std::to_string(x.joints) +
                                 " joint(s), the scenario has " + std::to_string(dof));
}

void count_mode(std::array<long, 4>& counts, std::uint8_t mode) {
  if (mode <= 3) ++counts[mode];
}

// Warnings for the ticks a side sent that the recording lacks between its first and last.
void warn_gaps(const Samples& side, const char* role, std::vector<std::string>& warnings) {
  if (side.empty()) return;
  const std::uint64_t span =
      static_cast<std::uint64_t>(minus(side.rbegin()->first, side.begin()->first)) + 1;
  const std::uint64_t missing = span - side.size();
  if (span > side.size())
    warnings.push_back(
        "the recording lacks " + std::to_string(missing) + " of the " + role + "'s ticks " +
        std::to_string(side.begin()->first) + ".." + std::to_string(side.rbegin()->first) +
        " (not sent in time or not received by the recorder): those rows are "
        "left out" +
        (std::string(role) == "follower" ? ", and the energies leave out their power" : ""));
}

void warn_unknown(long count, std::int64_t first, const char* role, const char* remote,
                  std::vector<std::string>& warnings) {
  if (count > 0)
    warnings.push_back(std::to_string(count) + " of the " + role +
                       "'s ticks (the first: " + std::to_string(first) + ") echo a " + remote +
                       " sample the recording lacks: their " + remote + " state is NaN");
}

// What each side held of the other at each of its ticks, and the follower's recomputed
// force and energies; built in place (the views point into the initial samples).
struct Views {
  sim::StateSample initial_f, initial_l;  // each side's configured initial state
  std::map<std::int64_t, Held> held_l, held_f;
  std::map<std::int64_t, FollowerTick> follower;

  void build(const Recording& r, const config::Scenario& s, std::vector<std::string>& warnings) {
    const Samples& L = r.pair.leader;
    const Samples& F = r.pair.follower;
    long unknown_l = 0, unknown_f = 0;
    std::int64_t first_l = 0, first_f = 0;
    initial_f = initial_sample(s, control::Role::kFollower);
    initial_l = initial_sample(s, control::Role::kLeader);
    held_l = held_views(L, F, initial_f, s.runtime.clock_sync, unknown_l, first_l);
    held_f = held_views(F, L, initial_l, s.runtime.clock_sync, unknown_f, first_f);
    follower = follower_ticks(s, F, held_f);
    warn_gaps(L, "leader", warnings);
    warn_gaps(F, "follower", warnings);
    warn_unknown(unknown_l, first_l, "leader", "follower", warnings);
    warn_unknown(unknown_f, first_f, "follower", "leader", warnings);
    if (F.begin()->first > 0)
      warnings.push_back("the recording's follower samples start at tick " +
                         std::to_string(F.begin()->first) + ": the energies sum from there");
  }
};

}  // namespace

io::MergedLogs merge_recording(const Recording& r, const config::Scenario& s) {
  const int n = s.dof();
  const double h = s.control_period;
  const Samples& L = r.pair.leader;
  const Samples& F = r.pair.follower;
  check_joints(L, "leader", n, r.path);
  check_joints(F, "follower", n, r.path);
  const long K = std::lround(s.duration / h);
  io::MergedLogs m(n);
  m.leader_rows = L.size();
  m.follower_rows = F.size();
  if (L.empty() || F.empty())
    throw io::RunLogError(r.path + ": no state samples of the " +
                               (L.empty() ? "leader" : "follower") + " of pair " +
                               std::to_string(r.pair.pair));
  Views v;
  v.build(r, s, m.warnings);

  const sim::Columns& cols = m.log.columns();
  sim::MetricsAccumulator acc(sim::MetricsAccumulator::settle_tick(s.duration, h));
  Eigen::VectorXd ql(n), qf(n), ql_rx(n);
  long beyond = 0;
  for (const auto& [k, l] : L) {
    const auto fi = F.find(k);
    if (fi == F.end() || k < 0) continue;
    if (k > K) {
      ++beyond;
      continue;
    }
    const TickSample& f = fi->second;
    const Held& hl = v.held_l.at(k);
    const Held& hf = v.held_f.at(k);
    const FollowerTick& x = v.follower.at(k);
    double* row = m.log.append();
    row[cols.t] = static_cast<double>(k) * h;
    for (int c = 0; c < n; ++c) {
      row[cols.ql + c] = ql[c] = l.q()[c];
      row[cols.dql + c] = l.qd()[c];
      row[cols.qf_rx + c] = hl.q != nullptr ? hl.q[c] : kNan;
      row[cols.taul + c] = l.tau()[c];
      row[cols.xil + c] = kNan;
      row[cols.qf + c] = qf[c] = f.q()[c];
      row[cols.dqf + c] = f.qd()[c];
      row[cols.ql_rx + c] = ql_rx[c] = hf.q != nullptr ? hf.q[c] : kNan;
      row[cols.tauf + c] = f.tau()[c];
      row[cols.xif + c] = kNan;
    }
    row[cols.d_bwd] = hl.delay;
    row[cols.fe] = x.fe;
    row[cols.fe_meas] = f.force();
    row[cols.d_fwd] = hf.delay;
    row[cols.e_follower] = x.e_follower;
    row[cols.e_leader] = x.e_leader;
    // The same expressions as sim::Simulation::run and io::merge_run_logs.
    acc.add(k, (ql - qf).norm(), (ql_rx - qf).norm(), x.e_follower, x.e_leader, x.fe);
    count_mode(m.leader_modes, l.mode);
    count_mode(m.follower_modes, f.mode);
    if (m.log.rows() == 1) m.first_tick = static_cast<long>(k);
    m.last_tick = static_cast<long>(k);
  }
  if (m.log.rows() == 0)
    throw io::RunLogError(r.path + ": the leader (ticks " + std::to_string(L.begin()->first) +
                               ".." + std::to_string(L.rbegin()->first) +
                               ") and the follower (ticks " + std::to_string(F.begin()->first) +
                               ".." + std::to_string(F.rbegin()->first) +
                               ") have no tick in common within 0.." + std::to_string(K));
  if (beyond > 0)
    m.warnings.push_back("the recording goes on " + std::to_string(beyond) +
                         " tick(s) beyond the " + std::to_string(K + 1) + " ticks of " +
                         std::to_string(s.duration) + " s: using ticks up to " + std::to_string(K));
  m.metrics = acc.result();
  return m;
}

namespace {
// ProcessStatus.fault as <role>.json names it (runtime's WireFault).
const char* fault_name(std::uint8_t f) {
  static constexpr const char* kNames[] = {"none", "duplicate_peer", "no_peer",
                                           "credentials_expired"};
  return f < 4 ? kNames[f] : "unknown";
}
}  // namespace

nlohmann::json recording_runtime_json(const Recording& r, std::vector<std::string>& warnings) {
  using nlohmann::json;
  json rt = json::object();
  for (const char* role : {"leader", "follower"}) {
    const auto it = r.pair.status.find(role);
    if (it == r.pair.status.end()) {
      warnings.push_back(r.path + ": no teleop/status report of the " + role + " of pair " +
                         std::to_string(r.pair.pair) + "; its counters are left out");
      rt[role] = json::object();
      continue;
    }
    const StatusMessage& m = it->second;
    rt[role] = {{"overruns", m.overruns},
                {"rejected", m.rejected},
                {"safe_hold_entries", m.safe_hold_entries},
                {"samples_received", m.samples_received},
                {"lost", m.lost},
                {"fault", fault_name(m.fault)}};
  }
  warnings.push_back(r.path +
                     ": the loops' period jitter is not in a recording (it is in "
                     "<role>.json); left out of the summary");
  json channel = json::object();
  for (const auto& [dir, name] : {std::pair{0, "forward"}, {1, "backward"}}) {
    const auto it = r.pair.stats.find(dir);
    if (it == r.pair.stats.end()) {
      warnings.push_back(r.path + ": no teleop/channel/stats report of the " + name +
                         " direction; left out of the summary");
      continue;
    }
    const StatsMessage& m = it->second;
    channel[name] = {{"received", m.received},
                     {"forwarded", m.forwarded},
                     {"dropped", m.dropped},
                     {"duplicated", m.duplicated},
                     {"upstream_lost", m.upstream_lost},
                     {"release_error_us",
                      {{"p50", m.release_error_p50_us},
                       {"p99", m.release_error_p99_us},
                       {"max", m.release_error_max_us}}}};
  }
  rt["channel"] = channel;
  rt["source"] = "recording";
  return rt;
}

}  // namespace teleop::mcap
