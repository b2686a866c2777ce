// sample_injector: a misbehaving participant for the runtime's fault suite (issue 10; and
// issue 3's "A test publisher injects bad samples"). It listens to a pair's real traffic to
// learn the current sender session, seq, time and position, then publishes forged samples
// of one kind on the topics the endpoints (or the channel) read:
//
//   malformed      to both endpoints, each of six classes `--count` times at 100 Hz: NaN,
//                  wrong DOF, wrong pair, joint limits exceeded, wrong role, session 0.
//                  Marker values (3.33 rad, 10 rad) let the test check that none reached a
//                  controller.
//   seq_max        to the follower: the real session, seq near INT64_MAX
//   old_seq        to the follower: the real session, a seq already used
//   t_future       to the follower: the real session, the next seq, t_send 1 h ahead
//   t_past         to the follower: the real session, the next seq, t_send 1 h back
//   position_step  to the follower: the real session, the next seq, q_2 moved by 2 rad
//   position_jump  to the follower: the real session, a seq 200 ahead (inside the seq
//                  window), q_2 moved by 1.54 rad (issue 22)
//   force_spike    to the leader: the follower's real session, a seq 3 ahead, a finite
//                  contact force of `--force` N (issue 22)
//   one_stranger   to the follower: `--count` samples of a random session with
//                  seq = the current tick (from `--start-at`), t_send = now; nothing
//                  learnt from the traffic (issue 22)
//   second_leader  to the follower: a second session of plausible samples at 1 kHz for
//                  `--count` ms (the real q plus 1.4 rad on joint 1), as a second leader
//   wire_version   to the follower: the real session, the next seq, the wire_version of
//                  another tree (kWireVersion + 1): a program built from another layout
//   channel_future to the channel: the leader's real session, the next seq, t_send 1 h ahead
//   channel_min    to the channel: the same with t_send = INT64_MIN
//   stranger       a participant without DDS Security credentials (issue 13): reads every
//                  topic of the run and, for `--count` ms at 1 kHz, publishes plausible
//                  samples on the four state topics; does not wait for a match. Prints
//                  "matched_readers N", "matched_writers N" (the most seen at once),
//                  "received N" (samples of any topic) and "sent N".
//
//   sample_injector --domain N --kind KIND [--pair P] [--dof n] [--count C]
//                   [--delay-start S] [--interval MS] [--force N] [--start-at NS]
//                   [--transport cyclonedds|fastdds]
// Prints "<class> <sent>" per line. Exit 0, or 3 if no endpoint matched within 10 s.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "teleop/transport/dds_state_link.hpp"
#include "teleop/transport/transport_factory.hpp"

using namespace teleop::transport;

namespace {

std::int64_t realtime_now() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The newest real sample seen on one topic. The injector's readers also receive what its
// own writers publish: a sample with a (session, seq) marked as forged is not taken for
// real (position_jump and force_spike mark theirs, or each forgery would build on the last
// one).
struct Snoop {
  std::mutex mu;
  WireState last;
  bool have = false;
  std::vector<std::pair<std::uint64_t, std::int64_t>> forged;  // (session, seq)
  void on(const WireState& s) {
    std::lock_guard<std::mutex> lock(mu);
    if (std::find(forged.begin(), forged.end(), std::make_pair(s.session, s.seq)) != forged.end())
      return;
    if (!have || s.seq > last.seq || s.session != last.session) last = s;
    have = true;
  }
  void forging(const WireState& s) {
    std::lock_guard<std::mutex> lock(mu);
    forged.emplace_back(s.session, s.seq);
  }
  bool get(WireState& out) {
    std::lock_guard<std::mutex> lock(mu);
    out = last;
    return have;
  }
};

bool wait_for(const std::function<bool()>& ok, double seconds) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<long>(seconds * 1e3));
  while (!ok()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

int malformed(StateWriter& to_follower, StateWriter& to_leader, std::uint32_t pair, int dof,
              int count, Snoop& leader_real, Snoop& follower_real) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const char* names[6] = {"non_finite", "dof", "pair", "joint_limits", "role", "session"};
  int sent[6] = {};
  for (int i = 0; i < count; ++i) {
    for (int kind = 0; kind < 6; ++kind) {
      for (int side = 0; side < 2; ++side) {
        WireState real;
        (side == 0 ? leader_real : follower_real).get(real);
        WireState s;
        s.pair = pair;
        s.role = side == 0 ? kWireLeader : kWireFollower;  // the role the receiver expects
        s.session = real.session;
        s.seq = real.seq + 1;
        s.t_send_ns = realtime_now();
        s.echo_seq = -1;
        s.mode = kWireEngaged;
        s.n_joints = dof;
        s.n_force = 1;
        for (int j = 0; j < dof; ++j) s.q[static_cast<std::size_t>(j)] = 3.33;
        switch (kind) {
          case 0:
            s.q[0] = nan;
            break;
          case 1:
            s.n_joints = dof + 1;
            break;
          case 2:
            s.pair = pair + 7;
            break;
          case 3:
            s.q[0] = 10.0;
            s.qd[0] = 1e3;
            break;
          case 4:
            s.role = side == 0 ? kWireFollower : kWireLeader;
            break;
          case 5:
            s.session = 0;
            break;
        }
        (side == 0 ? to_follower : to_leader).publish(s);
      }
      ++sent[kind];
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (int kind = 0; kind < 6; ++kind) std::printf("%s %d\n", names[kind], sent[kind]);
  return 0;
}

// Everything a participant without credentials could try: subscribe to every topic the
// programs use and publish on every topic they read, each state sample a plausible leader or
// follower state (the configured initial positions shifted by 1.4 rad on joint 1).
int stranger(const std::string& transport, int domain, std::uint32_t pair, int dof, int ms) {
  try {
    auto bus = make_bus(transport, {domain, 8});
    const std::string part = pair_partition(pair);
    // Its own samples come back to its own readers (one participant, the same topics): only
    // other sessions count, and each state reader's match with its own writer is taken off.
    const std::uint64_t session = 0x5742'a6e7'0000'0000ULL | pair;
    std::atomic<long> received{0};
    const auto count = [&](const WireState& s) {
      if (s.session < session || s.session > session + 3) received.fetch_add(1);
    };
    std::vector<std::unique_ptr<Subscription>> subs;
    std::vector<std::unique_ptr<StateWriter>> writers;
    for (const char* t :
         {kLeaderStateTopic, kFollowerStateTopic, kLeaderDelayedTopic, kFollowerDelayedTopic}) {
      subs.push_back(bus->state_reader(t, part, count));
      writers.push_back(bus->state_writer(t, part));
    }
    subs.push_back(bus->status_reader([&](const StatusReport&) { received.fetch_add(1); }));
    subs.push_back(bus->stats_reader([&](const ChannelStatsReport&) { received.fetch_add(1); }));
    int max_readers = 0, max_writers = 0;
    long sent = 0;
    const int self = static_cast<int>(writers.size());
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < ms; ++i) {
      int r = 0, w = 0;
      for (const auto& s : subs) r += s->matched();
      for (const auto& x : writers) w += x->matched();
      max_readers = std::max(max_readers, r - self);
      max_writers = std::max(max_writers, w - self);
      for (std::size_t t = 0; t < writers.size(); ++t) {
        WireState s;
        s.pair = pair;
        s.role = (t % 2 == 0) ? kWireLeader : kWireFollower;
        s.session = session + t;
        s.seq = i + 1;
        s.t_send_ns = realtime_now();
        s.echo_seq = -1;
        s.mode = kWireEngaged;
        s.n_joints = dof;
        s.n_force = 1;
        for (int j = 0; j < dof; ++j)
          s.q[static_cast<std::size_t>(j)] = (t % 2 == 0 ? 0.4 : 0.2) + j * 0.8;
        s.q[0] += 1.4;
        if (writers[t]->publish(s)) ++sent;
      }
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
    }
    std::printf("matched_readers %d\nmatched_writers %d\nreceived %ld\nsent %ld\n", max_readers,
                max_writers, received.load(), sent);
    return 0;
  } catch (const DdsError& e) {
    std::fprintf(stderr, "sample_injector: %s\n", e.what());
    return 3;
  }
}

// A participant that knows only the run's time origin: a session of its own, seq = the
// sender's current tick, t_send = now, the configured-looking positions.
int one_stranger(StateWriter& to_follower, std::uint32_t pair, int dof, int count,
                 std::int64_t start_at, int interval_ms) {
  std::random_device rd;
  std::uint64_t session = 0;
  while (session == 0) session = (static_cast<std::uint64_t>(rd()) << 32) | rd();
  for (int i = 0; i < count; ++i) {
    WireState s;
    s.pair = pair;
    s.role = kWireLeader;
    s.session = session;
    s.t_send_ns = realtime_now();
    s.seq = std::max<std::int64_t>(0, (s.t_send_ns - start_at) / 1'000'000);  // h = 1 ms
    s.echo_seq = -1;
    s.mode = kWireEngaged;
    s.n_joints = dof;
    s.n_force = 1;
    for (int j = 0; j < dof; ++j) s.q[static_cast<std::size_t>(j)] = 0.5;
    to_follower.publish(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(interval_ms));
  }
  std::printf("one_stranger %d\n", count);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("sample_injector: publishes forged state samples for the fault suite");
  int domain = -1, dof = 2, count = 20;
  unsigned pair = 0;
  double delay_start = 0.0, force = 1e5;
  int interval_ms = 10;
  std::int64_t start_at = 0;
  std::string kind = "malformed", transport = kCycloneDds;
  app.add_option("--domain", domain)->required();
  app.add_option("--pair", pair);
  app.add_option("--dof", dof);
  app.add_option("--count", count, "samples of each class (second_leader: ms of publishing)");
  app.add_option("--kind", kind, "what to forge")
      ->check(CLI::IsMember({"malformed", "seq_max", "old_seq", "t_future", "t_past",
                             "position_step", "second_leader", "channel_future", "channel_min",
                             "stranger", "position_jump", "force_spike", "one_stranger",
                             "wire_version"}));
  app.add_option("--transport", transport,
                 "cyclonedds or fastdds (its environment as the programs')")
      ->check(CLI::IsMember(transport_names()));
  app.add_option("--delay-start", delay_start, "s to wait after matching before injecting");
  app.add_option("--interval", interval_ms, "ms between forged samples (not second_leader)")
      ->check(CLI::Range(1, 10000));
  app.add_option("--force", force, "N: the force_spike's contact force");
  app.add_option("--start-at", start_at, "epoch ns of the run's t = 0 (one_stranger)");
  CLI11_PARSE(app, argc, argv);
  if (kind == "stranger") return stranger(transport, domain, pair, dof, count);
  try {
    auto bus = make_bus(transport, {domain, 8});
    const std::string part = pair_partition(pair);
    // What the endpoints receive (the channel's output) and what the channel receives.
    Snoop leader_delayed, follower_delayed, leader_raw;
    auto s1 = bus->state_reader(kLeaderDelayedTopic, part,
                                [&](const WireState& s) { leader_delayed.on(s); });
    auto s2 = bus->state_reader(kFollowerDelayedTopic, part,
                                [&](const WireState& s) { follower_delayed.on(s); });
    auto s3 =
        bus->state_reader(kLeaderStateTopic, part, [&](const WireState& s) { leader_raw.on(s); });
    const bool to_channel = kind.rfind("channel_", 0) == 0;
    auto to_follower = bus->state_writer(to_channel ? kLeaderStateTopic : kLeaderDelayedTopic, part);
    auto to_leader = bus->state_writer(kFollowerDelayedTopic, part);
    // Matched, and real traffic seen (a match alone is no proof that data flows).
    WireState probe;
    if (!wait_for([&] { return to_follower->matched() > 0 && to_leader->matched() > 0; }, 10.0) ||
        !wait_for([&] { return leader_delayed.get(probe) && follower_delayed.get(probe); },
                  10.0)) {
      std::fprintf(stderr, "sample_injector: no endpoint matched, or no traffic\n");
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_start));
    if (kind == "malformed")
      return malformed(*to_follower, *to_leader, pair, dof, count, leader_delayed,
                       follower_delayed);
    if (kind == "one_stranger")
      return one_stranger(*to_follower, pair, dof, count, start_at, interval_ms);

    int sent = 0;
    if (kind == "second_leader") {
      // A second leader: its own session, seq and t_send like the real one's (so every
      // window passes), positions 1.4 rad off. 1 kHz on absolute deadlines.
      const std::uint64_t session = 0x5ec0'0d1e'ade7'0000ULL | static_cast<std::uint64_t>(pair);
      auto next = std::chrono::steady_clock::now();
      for (int i = 0; i < count; ++i) {
        WireState s;
        leader_delayed.get(s);
        s.session = session;
        s.q[0] += 1.4;
        s.t_send_ns = realtime_now() - (s.t_receive_ns - s.t_send_ns);
        to_follower->publish(s);
        ++sent;
        next += std::chrono::milliseconds(1);
        std::this_thread::sleep_until(next);
      }
    } else {
      // One forged sample every `interval` ms, each from the newest real one.
      const bool to_leader_side = kind == "force_spike";
      Snoop& real = to_channel ? leader_raw : to_leader_side ? follower_delayed : leader_delayed;
      for (int i = 0; i < count; ++i) {
        WireState s;
        real.get(s);
        const std::int64_t hour = 3'600'000'000'000;
        if (kind == "seq_max") {
          s.seq = std::numeric_limits<std::int64_t>::max() - i;
        } else if (kind == "old_seq") {
          s.seq -= 5;
        } else if (kind == "t_future" || kind == "channel_future") {
          s.seq += 1;
          s.t_send_ns += hour;
        } else if (kind == "t_past") {
          s.seq += 1;
          s.t_send_ns -= hour;
        } else if (kind == "wire_version") {
          s.seq += 1;
          s.wire_version = static_cast<std::uint16_t>(teleop::transport::kWireVersion + 1);
        } else if (kind == "channel_min") {
          s.seq += 1;
          s.t_send_ns = std::numeric_limits<std::int64_t>::min();
        } else if (kind == "position_step") {
          s.seq += 1;
          s.q[1] += 2.0;
        } else if (kind == "position_jump") {
          s.seq += 200;
          s.q[1] += 1.54;
        } else if (kind == "force_spike") {
          s.seq += 3;
          s.force[0] = force;
        }
        if (kind == "position_jump" || to_leader_side) real.forging(s);  // each from a real one
        (to_leader_side ? to_leader : to_follower)->publish(s);
        ++sent;
        std::this_thread::sleep_for(std::chrono::milliseconds(interval_ms));
      }
    }
    std::printf("%s %d\n", kind.c_str(), sent);
  } catch (const DdsError& e) {
    std::fprintf(stderr, "sample_injector: %s\n", e.what());
    return 3;
  }
  return 0;
}
