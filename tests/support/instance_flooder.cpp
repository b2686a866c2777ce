// instance_flooder: a participant that floods the state topics with ever new `pair` keys (issue
// 22, "Instance floods"). Every sample it sends carries a key no pair of the run uses, so a
// reader that kept an instance per key would grow by one instance per sample and, when the
// flooder leaves, have all of them to unregister at once.
//
//   instance_flooder --domain N [--pair P] [--topics LIST] [--rate HZ] [--duration S]
//                    [--key-base K] [--transport cyclonedds|fastdds]
//                    [--rt-priority N] [--pki DIR --identity ID]
//
// LIST: comma-separated state topics (default: the four of docs/runtime.md), all published in
// the partition of pair P, the one the run's readers are in. The keys count up from K (default
// 1000). --pki/--identity: DDS Security with that identity's credentials (e.g. leader-0, which
// may publish teleop/leader/state in teleop-pair-0). Waits up to 10 s for every writer to match
// a reader, then publishes --rate samples per second (spread over the topics) for --duration s
// and exits. Prints "matched N" (writers matched before the flood) and "sent N" (samples the
// middleware accepted). Exit 0, or 3 if a writer matched nothing within 10 s.

#include <pthread.h>
#include <sched.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "teleop/security/pki.hpp"
#include "teleop/transport/dds_state_link.hpp"
#include "teleop/transport/transport_factory.hpp"

using namespace teleop::transport;

namespace {

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string t; std::getline(ss, t, ',');)
    if (!t.empty()) out.push_back(t);
  return out;
}

bool all_matched(const std::vector<std::unique_ptr<StateWriter>>& ws) {
  for (const auto& w : ws)
    if (w->matched() == 0) return false;
  return true;
}

// A leader sample of the largest size the IDL allows (32 joints, 6 forces), of pair `key`: the
// most a reader that kept it would keep.
WireState forged(std::uint32_t key, std::int64_t seq) {
  WireState s;
  s.pair = key;
  s.role = kWireLeader;
  s.session = 0x5eed0000u + key;
  s.seq = seq;
  s.mode = kWireEngaged;
  s.n_joints = kMaxJoints;
  s.n_force = kMaxForce;
  s.q.fill(0.1);
  return s;
}

// SCHED_FIFO at `priority` for this thread (0: leave it): a flooder on another machine has a CPU
// of its own; on this shared one it needs a priority to reach its rate (below the loops').
void promote(int priority) {
  if (priority <= 0) return;
  sched_param sp{};
  sp.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
    std::fprintf(stderr, "instance_flooder: no SCHED_FIFO (running at the normal policy)\n");
}

// Publishes `rate` samples per second for `seconds`, round robin over the writers, each with
// a new key: rate/1000 each millisecond, not caught up when late (a burst would overflow the
// receivers' socket buffers and reach them less than a steady flood does).
long flood(const std::vector<std::unique_ptr<StateWriter>>& ws, double rate, double seconds,
           std::uint32_t key_base) {
  using clock = std::chrono::steady_clock;
  const auto end = clock::now() + std::chrono::duration<double>(seconds);
  const double per_ms = rate / 1000.0;
  std::uint32_t key = key_base;
  long sent = 0, n = 0;
  double owed = 0.0;
  for (auto next = clock::now(); clock::now() < end; next += std::chrono::milliseconds(1)) {
    std::this_thread::sleep_until(next);
    if (clock::now() > next + std::chrono::milliseconds(1)) next = clock::now();  // no catching up
    for (owed += per_ms; owed >= 1.0; owed -= 1.0, ++n) {
      const auto& w = ws[static_cast<std::size_t>(n) % ws.size()];
      if (w->publish(forged(key++, n + 1))) ++sent;
    }
  }
  return sent;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("instance_flooder: floods the state topics with ever new pair keys");
  int domain = 0;
  std::uint32_t pair = 0, key_base = 1000;
  double rate = 20000.0, duration = 3.0;
  std::string topics = std::string(kLeaderStateTopic) + "," + kFollowerStateTopic + "," +
                       kLeaderDelayedTopic + "," + kFollowerDelayedTopic;
  std::string transport = kCycloneDds, pki, identity;
  int rt_priority = 0;
  app.add_option("--domain", domain)->required();
  app.add_option("--pair", pair, "the partition (teleop-pair-P) to publish in");
  app.add_option("--topics", topics, "comma-separated state topics");
  app.add_option("--rate", rate, "samples per second, all topics together")
      ->check(CLI::PositiveNumber);
  app.add_option("--duration", duration, "s of flooding")->check(CLI::PositiveNumber);
  app.add_option("--key-base", key_base, "the first key");
  app.add_option("--transport", transport)->check(CLI::IsMember({kCycloneDds, kFastDds}));
  app.add_option("--rt-priority", rt_priority, "SCHED_FIFO priority of the flooding thread");
  app.add_option("--pki", pki, "PKI directory (DDS Security)");
  app.add_option("--identity", identity, "identity in --pki, e.g. leader-0");
  CLI11_PARSE(app, argc, argv);
  if (pki.empty() != identity.empty()) {
    std::fprintf(stderr, "instance_flooder: --pki and --identity go together\n");
    return 2;
  }
  try {
    BusOptions bo(domain, 8);
    if (!pki.empty()) {
      const teleop::security::IdentityFiles f = teleop::security::identity_files(pki, identity);
      bo.security = {f.identity_ca,    f.identity_certificate, f.private_key,
                     f.permissions_ca, f.governance,           f.permissions};
    }
    auto bus = make_bus(transport, bo);
    std::vector<std::unique_ptr<StateWriter>> ws;
    for (const std::string& t : split(topics))
      ws.push_back(bus->state_writer(t, pair_partition(pair)));
    if (ws.empty()) {
      std::fprintf(stderr, "instance_flooder: --topics names no topic\n");
      return 2;
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!all_matched(ws) && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    int matched = 0;
    for (const auto& w : ws) matched += w->matched() > 0 ? 1 : 0;
    std::printf("matched %d\n", matched);
    if (matched < static_cast<int>(ws.size())) return 3;
    promote(rt_priority);
    std::printf("sent %ld\n", flood(ws, rate, duration, key_base));
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "instance_flooder: %s\n", e.what());
    return 3;
  }
  return 0;
}
