// teleop::transport over Cyclone DDS, loopback only (docs/system.md, "DDS configuration").
// Two links in one process talk through Cyclone exactly as two processes would, minus
// the sockets: enough to check QoS matching, the pair filter and every field's round trip.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "teleop/transport/dds_state_link.hpp"
#include "wire_state_support.hpp"

namespace {

using namespace std::chrono_literals;
using teleop::transport::DdsOptions;
using teleop::transport::make_dds_state_link;
using teleop::transport::StateLink;
using teleop::transport::WireState;

// Never the default Cyclone configuration (it would use the external interface): the
// loopback file is set before the first DDS entity exists, in a global environment.
class LoopbackEnv : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string uri = std::string("file://") + TELEOP_SOURCE_DIR + "/config/dds/loopback.xml";
    ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);
  }
};
const auto* const kEnv = ::testing::AddGlobalTestEnvironment(new LoopbackEnv);

// A domain id of our own per test: concurrent test processes (ctest -j, other users of
// the box) do not see each other. Domains 100..199 are reserved for this test binary;
// each test in it takes the next one.
int fresh_domain() {
  static std::atomic<int> next{0};
  return 100 + static_cast<int>((getpid() + next.fetch_add(7)) % 100);
}

DdsOptions leader_opts(int domain, std::uint32_t pair) {
  return {domain, "teleop/leader/state", "teleop/follower/state", pair, 8};
}
DdsOptions follower_opts(int domain, std::uint32_t pair) {
  return {domain, "teleop/follower/state", "teleop/leader/state", pair, 8};
}

using teleop::testing::expect_equal;
using teleop::testing::make_sample;

// Polls take_latest until a sample with seq >= want arrives or the (generous, for a
// loaded 2-core box) budget is spent; returns the newest sample seen.
bool poll_until_seq(StateLink& link, std::int64_t want, WireState& newest,
                    std::chrono::milliseconds budget = 5s) {
  const auto deadline = std::chrono::steady_clock::now() + budget;
  bool any = false;
  WireState s;
  while (std::chrono::steady_clock::now() < deadline) {
    while (link.take_latest(s)) {
      if (!any || s.seq > newest.seq) newest = s;
      any = true;
    }
    if (any && newest.seq >= want) return true;
    std::this_thread::sleep_for(2ms);
  }
  return false;
}

// Publishes s until `to` has received it (best effort may drop a sample legitimately),
// at most 10 times; the sample received is in got.
bool publish_until_received(StateLink& from, StateLink& to, const WireState& s, WireState& got) {
  for (int attempt = 0; attempt < 10; ++attempt) {
    from.publish(s);
    if (poll_until_seq(to, s.seq, got, 500ms)) return true;
  }
  return false;
}

TEST(DdsTransport, RoundTripsEveryFieldBothWays) {
  const int domain = fresh_domain();
  auto leader = make_dds_state_link(leader_opts(domain, 7));
  auto follower = make_dds_state_link(follower_opts(domain, 7));
  ASSERT_TRUE(leader->wait_matched(5s));
  ASSERT_TRUE(follower->wait_matched(5s));

  // Best effort on loopback inside one process is lossless in practice, but nothing below
  // relies on it: only the newest sample (seq 49) has to arrive, and it is re-sent (same
  // content) until seen, because best effort may drop a sample legitimately.
  constexpr int kDof = 7;
  constexpr std::int64_t kLast = 49;
  for (std::int64_t k = 0; k <= kLast; ++k) {
    EXPECT_TRUE(leader->publish(make_sample(7, 0, k, kDof)));
    EXPECT_TRUE(follower->publish(make_sample(7, 1, k, kDof)));
  }
  WireState at_follower, at_leader;
  bool got_f = false, got_l = false, resent = false;
  for (int attempt = 0; attempt < 10 && !(got_f && got_l); ++attempt) {
    got_f = got_f || poll_until_seq(*follower, kLast, at_follower, 500ms);
    got_l = got_l || poll_until_seq(*leader, kLast, at_leader, 500ms);
    if (!got_f) leader->publish(make_sample(7, 0, kLast, kDof));
    if (!got_l) follower->publish(make_sample(7, 1, kLast, kDof));
    resent = resent || !got_f || !got_l;
  }
  ASSERT_TRUE(got_f) << "follower never received the leader's seq " << kLast;
  ASSERT_TRUE(got_l) << "leader never received the follower's seq " << kLast;
  expect_equal(at_follower, make_sample(7, 0, kLast, kDof));
  expect_equal(at_leader, make_sample(7, 1, kLast, kDof));

  // Nothing new since the last call: take_latest reports none instead of repeating the
  // last one. (Skipped if seq 49 had to be re-sent: a late copy may legitimately arrive.)
  if (!resent) {
    std::this_thread::sleep_for(50ms);
    WireState again;
    EXPECT_FALSE(follower->take_latest(again));
    EXPECT_FALSE(leader->take_latest(again));
  }
}

TEST(DdsTransport, FullCapacitySequencesRoundTrip) {
  const int domain = fresh_domain();
  auto leader = make_dds_state_link(leader_opts(domain, 1));
  auto follower = make_dds_state_link(follower_opts(domain, 1));
  ASSERT_TRUE(leader->wait_matched(5s));
  ASSERT_TRUE(follower->wait_matched(5s));
  WireState s = make_sample(1, 0, 3, teleop::transport::kMaxJoints);
  s.n_force = teleop::transport::kMaxForce;
  for (int i = 0; i < s.n_force; ++i) s.force[static_cast<std::size_t>(i)] = -1.5 * i;
  WireState got;
  ASSERT_TRUE(publish_until_received(*leader, *follower, s, got));
  expect_equal(got, s);
}

// A writer that goes away unregisters its instance: the reader takes a key-only (invalid)
// sample into one of its receive slots, and Cyclone resets that slot's sequences. The
// next writer's full-capacity sample must still arrive whole, in the slot's own storage:
// before the slots were re-bound after each take, Cyclone malloc'd new buffers there that
// were never freed (the sanitizer build's LeakSanitizer fails this test on that).
TEST(DdsTransport, SamplesAfterAWriterLeftArriveWhole) {
  const int domain = fresh_domain();
  // Declared first, destroyed last: the follower goes while the last leader is still
  // there, so its last take was a valid sample (the condition of the leak).
  std::unique_ptr<StateLink> leader;
  auto follower = make_dds_state_link(follower_opts(domain, 4));
  WireState got;
  for (int round = 0; round < 3; ++round) {
    SCOPED_TRACE(round);
    leader = make_dds_state_link(leader_opts(domain, 4));
    ASSERT_TRUE(leader->wait_matched(5s));
    ASSERT_TRUE(follower->wait_matched(5s));
    WireState s = make_sample(4, 0, 10 * (round + 1), teleop::transport::kMaxJoints);
    s.n_force = teleop::transport::kMaxForce;
    ASSERT_TRUE(publish_until_received(*leader, *follower, s, got));
    expect_equal(got, s);
    if (round == 2) break;
    leader.reset();  // unregisters pair 4's instance: an invalid sample at the follower
    std::this_thread::sleep_for(200ms);
    EXPECT_FALSE(follower->take_latest(got)) << "an invalid sample was handed on";
  }
}

TEST(DdsTransport, IgnoresSamplesOfAnotherPair) {
  const int domain = fresh_domain();
  // Each pair has its own DDS partition, so another pair's link never reaches this one;
  // what is left to filter is a sender that puts a wrong pair id into pair 1's
  // partition: a raw writer in that partition, publishing pair-2 samples.
  auto bus = teleop::transport::make_dds_bus({domain, 8});
  auto leader_other =
      bus->state_writer("teleop/leader/state", teleop::transport::pair_partition(1));
  auto leader_mine = make_dds_state_link(leader_opts(domain, 1));  // pair 1
  auto follower = make_dds_state_link(follower_opts(domain, 1));
  ASSERT_TRUE(follower->wait_matched(5s));
  ASSERT_TRUE(leader_mine->wait_matched(5s));
  for (int i = 0; i < 500 && leader_other->matched() == 0; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_GT(leader_other->matched(), 0);

  // Pair 2 floods with higher seq numbers, then pair 1 sends one lower one. The
  // follower of pair 1 must only ever return pair 1's sample, although the pair-2 ones
  // are newer by seq (take_latest keeps the highest seq, so a missing pair filter would
  // return one of them). The final check, after a pause, catches pair-2 samples that
  // arrive after the pair-1 one (no ordering across writers).
  for (std::int64_t k = 100; k < 120; ++k) leader_other->publish(make_sample(2, 0, k, 2));
  WireState got;
  bool ok = false;
  int sends = 0;
  for (int attempt = 0; attempt < 10 && !ok; ++attempt) {
    leader_mine->publish(make_sample(1, 0, 5, 2));
    ++sends;
    const auto deadline = std::chrono::steady_clock::now() + 500ms;
    while (!ok && std::chrono::steady_clock::now() < deadline) {
      WireState s;
      if (follower->take_latest(s)) {
        ASSERT_EQ(s.pair, 1u) << "a sample of pair " << s.pair << " leaked through";
        got = s;
        ok = true;
      } else {
        std::this_thread::sleep_for(2ms);
      }
    }
  }
  ASSERT_TRUE(ok);
  expect_equal(got, make_sample(1, 0, 5, 2));
  // And the pair-2 flood is not waiting behind it either; any late arrival must be a
  // re-sent pair-1 copy.
  std::this_thread::sleep_for(100ms);
  WireState s;
  if (follower->take_latest(s)) {
    EXPECT_EQ(s.pair, 1u);
    EXPECT_GT(sends, 1);
  }
}

TEST(DdsTransport, WaitMatchedTimesOutWithoutPeer) {
  const int domain = fresh_domain();
  auto leader = make_dds_state_link(leader_opts(domain, 1));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(leader->wait_matched(300ms));
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 300ms);
  WireState s;
  EXPECT_FALSE(leader->take_latest(s));
}

TEST(DdsTransport, RejectsBadOptions) {
  DdsOptions o = leader_opts(fresh_domain(), 1);
  o.history_depth = 0;
  EXPECT_THROW(make_dds_state_link(o), teleop::transport::DdsError);
  o = leader_opts(fresh_domain(), 1);
  o.state_in_topic.clear();
  EXPECT_THROW(make_dds_state_link(o), teleop::transport::DdsError);
}

}  // namespace
