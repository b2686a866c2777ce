// libFuzzer target: runtime::PeerProtocol fed with arbitrary sample sequences (issue 10).
// The input is read as a stream of operations; each is either a sample (every field drawn
// from the input, with the receive time moving forward by a drawn amount) offered at the
// current tick, or the end of a tick (update). Besides sanitizer findings, it fails on a
// broken invariant of the protocol:
//   - the coupling stays in [0, 1] and the mode is one of starting, engaged, safe-hold;
//   - an accepted sample is well formed: the pair, the remote role, the DOF, finite values
//     within the limits, a non-zero session;
//   - within one session, accepted seqs increase, and no joint moves further between two
//     accepted samples than the velocity limit allows over their seq interval, except
//     across a resync (a stale lock re-anchored on its own session, counted).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "teleop/runtime/peer_protocol.hpp"

namespace {

using teleop::runtime::PeerProtocol;
using teleop::runtime::PeerProtocolConfig;
using teleop::transport::WireState;
namespace tp = teleop::transport;

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  template <typename T>
  T take() {
    T v{};
    const std::size_t k = n < sizeof(T) ? n : sizeof(T);
    std::memcpy(&v, p, k);
    p += k;
    n -= k;
    return v;
  }
  bool empty() const { return n == 0; }
};

// A double from the input, mostly near plausible values so the checks deep inside are
// reached, sometimes any bit pattern (NaN, inf, huge).
double value(Reader& r, double scale) {
  const std::uint8_t how = r.take<std::uint8_t>();
  if (how < 32) return r.take<double>();
  return scale * (static_cast<double>(r.take<std::int16_t>()) / 32768.0);
}

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_peer_protocol: invariant broken: %s\n", what);
    std::abort();
  }
}

// The protocol's configuration: the DOF, clock_sync and the time origin from the input.
PeerProtocolConfig draw_config(Reader& r) {
  PeerProtocolConfig c;
  c.pair = 1;
  c.remote_role = tp::kWireLeader;
  c.dof = 1 + r.take<std::uint8_t>() % 3;
  c.period = 1e-3;
  c.max_delay = 0.2;
  c.max_clock_offset = 0.05;
  c.clock_sync = (r.take<std::uint8_t>() & 1) == 0;
  c.t0_realtime_ns = (r.take<std::uint8_t>() & 1) ? 1'700'000'000'000'000'000 : 0;
  return c;
}

// One sample from the input: the bits of op choose which fields are plausible (the right
// pair, role, a small session, a seq near the last accepted one, a recent send time, the
// DOF) and which are drawn whole; the joints move from the last accepted position.
WireState draw_sample(Reader& r, std::uint8_t op, const PeerProtocolConfig& c, std::int64_t now_ns,
                      std::int64_t last_seq, const double* last_q) {
  WireState s;
  s.pair = (op & 1) ? 1 : r.take<std::uint8_t>();
  s.role = (op & 2) ? static_cast<std::uint8_t>(tp::kWireLeader) : r.take<std::uint8_t>();
  s.session = (op & 4) ? 1 + (r.take<std::uint8_t>() & 3) : r.take<std::uint64_t>();
  const std::uint8_t seq_how = r.take<std::uint8_t>();
  // Near the last accepted seq (wrapping, not overflowing), or anything.
  s.seq =
      seq_how < 128
          ? static_cast<std::int64_t>(static_cast<std::uint64_t>(last_seq) + 1u + (seq_how & 15u))
          : r.take<std::int64_t>();
  s.t_receive_ns = now_ns;
  s.t_send_ns =
      (op & 8) ? now_ns - 1'000'000 * std::int64_t{r.take<std::uint8_t>()} : r.take<std::int64_t>();
  s.mode = r.take<std::uint8_t>() % 5;
  s.n_joints = (op & 16) ? c.dof : r.take<std::int8_t>();
  s.n_force = r.take<std::uint8_t>() % 8;
  for (int i = 0; i < tp::kMaxJoints; ++i) {
    const auto j = static_cast<std::size_t>(i);
    s.q[j] = i < c.dof ? last_q[i] + value(r, 0.2) : 0.0;
    s.qd[j] = i < c.dof ? value(r, 5.0) : 0.0;
    s.tau[j] = i < c.dof ? value(r, 50.0) : 0.0;
  }
  s.force[0] = value(r, 20.0);
  return s;
}

// An accepted sample is well formed: the pair, the remote role, the DOF, a session, finite
// values within the limits.
void check_accepted(const WireState& s, const PeerProtocolConfig& c) {
  check(s.pair == c.pair && s.role == c.remote_role && s.n_joints == c.dof, "well formed");
  check(s.session != 0, "a session");
  for (int i = 0; i < c.dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    check(std::isfinite(s.q[j]) && std::isfinite(s.qd[j]) && std::isfinite(s.tau[j]), "finite");
    check(std::fabs(s.q[j]) <= c.joint_limit && std::fabs(s.qd[j]) <= c.velocity_limit,
          "within the limits");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader r{data, size};
  const PeerProtocolConfig c = draw_config(r);
  PeerProtocol p(c);

  std::int64_t now_ns = 1'700'000'000'000'000'000;  // the receiver's clock
  double t = 0.0;
  std::uint64_t last_session = 0;
  std::int64_t last_seq = -1;
  std::uint64_t last_resyncs = 0;
  double last_q[tp::kMaxJoints] = {};
  while (!r.empty()) {
    const std::uint8_t op = r.take<std::uint8_t>();
    if (op < 64) {  // end of the tick
      p.update(t);
      t += 1e-3 * (1 + op % 8);
      now_ns += 1'000'000 * (1 + op % 8);
      check(p.coupling() >= 0.0 && p.coupling() <= 1.0, "coupling in [0, 1]");
      check(p.mode() == tp::kWireStarting || p.mode() == tp::kWireEngaged ||
                p.mode() == tp::kWireSafeHold,
            "a known mode");
      continue;
    }
    WireState s = draw_sample(r, op, c, now_ns, last_seq, last_q);
    if (!p.offer(s, t)) continue;
    check_accepted(s, c);
    // A stale lock that re-anchors on its own session (counted in resyncs, through
    // safe-hold and the re-arm) may take a lower seq: by design, so that one forged
    // sample with a far seq cannot lock the real stream out (docs/runtime.md).
    const bool resynced = p.resyncs() != last_resyncs;
    last_resyncs = p.resyncs();
    if (s.session == last_session && last_seq >= 0 && !resynced) {
      check(s.seq > last_seq, "seq increases within a session");
      const double allowed =
          c.velocity_limit * static_cast<double>(s.seq - last_seq) * c.period + 1e-9;
      for (int i = 0; i < c.dof; ++i)
        check(std::fabs(s.q[static_cast<std::size_t>(i)] - last_q[i]) <= allowed,
              "no position step beyond the velocity limit");
    }
    last_session = s.session;
    last_seq = s.seq;
    for (int i = 0; i < c.dof; ++i) last_q[i] = s.q[static_cast<std::size_t>(i)];
  }
  return 0;
}
