// teleop::transport over Fast DDS and across vendors, loopback only (issue 12;
// docs/transport.md). A Cyclone and a Fast DDS participant in one process talk over UDP on
// 127.0.0.1 exactly as two processes would: every field round trip, both ways; the status
// and stats reports; a sample whose sequence is over its IDL bound, sent by a raw Fast DDS
// writer (Fast DDS does not enforce bounds), rejected and counted by the Fast DDS reader and
// never delivered by Cyclone; the Fast DDS publish and receive paths allocating nothing in
// steady state; and pair readers created and deleted while writers of another participant
// flood them (the teardown). Data is only ever taken as proof that data flows, never a match.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "alloc_counter.hpp"
#include "dds_loopback_env.hpp"
#include "teleop/transport/transport_factory.hpp"
#include "wire_state_support.hpp"
#include "teleopPubSubTypes.h"  // fastddsgen's types of idl/teleop.idl (the build's)

namespace {

using namespace std::chrono_literals;
using teleop::testing::g_counting;
using teleop::testing::t_allocations;
using namespace teleop::transport;

// Domains 200..229 for this binary (test_dds_transport: 100..199, the program tests 20..99);
// each case takes the next one, under the ctest lock of the DDS tests.
int fresh_domain() {
  static std::atomic<int> next{0};
  return 200 + static_cast<int>((getpid() + next.fetch_add(7)) % 30);
}

using teleop::testing::expect_equal;
using teleop::testing::make_sample;

std::unique_ptr<StateLink> link(const char* transport, int domain, bool leader,
                                std::uint32_t pair) {
  std::shared_ptr<Bus> bus = make_bus(transport, BusOptions{domain, 8});
  return make_state_link(bus, leader ? kLeaderStateTopic : kFollowerStateTopic,
                         leader ? kFollowerStateTopic : kLeaderStateTopic, pair);
}

// Publishes numbered samples at 1 kHz on `from` until `to` has taken one with seq >= 50
// after the first arrival (discovery across vendors takes about a second: up to 10 s here),
// then returns the newest taken; false if nothing arrived.
bool exchange(StateLink& from, StateLink& to, std::uint8_t role, int dof, int nf, WireState& got) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  std::int64_t seq = 0, first = -1;
  WireState s;
  while (std::chrono::steady_clock::now() < deadline) {
    from.publish(make_sample(1, role, ++seq, dof, nf));
    std::this_thread::sleep_for(1ms);
    while (to.take_next(s)) {
      if (first < 0) first = s.seq;
      got = s;
    }
    if (first >= 0 && got.seq >= first + 50) return true;
  }
  return first >= 0;
}

// Every field bit-exact, full-bound sequences included, each way between the vendors.
TEST(CrossVendor, StateSamplesRoundTripBitExactBothWays) {
  const int domain = fresh_domain();
  for (const auto& [writer_vendor, reader_vendor] :
       {std::pair{kFastDds, kCycloneDds}, std::pair{kCycloneDds, kFastDds},
        std::pair{kFastDds, kFastDds}}) {
    SCOPED_TRACE(std::string(writer_vendor) + " -> " + reader_vendor);
    auto leader = link(writer_vendor, domain, true, 1);
    auto follower = link(reader_vendor, domain, false, 1);
    for (const auto& [dof, nf] : {std::pair{2, 3}, std::pair{kMaxJoints, kMaxForce}}) {
      WireState got;
      ASSERT_TRUE(exchange(*leader, *follower, kWireLeader, dof, nf, got));
      expect_equal(got, make_sample(1, kWireLeader, got.seq, dof, nf));
      ASSERT_TRUE(exchange(*follower, *leader, kWireFollower, dof, nf, got));
      expect_equal(got, make_sample(1, kWireFollower, got.seq, dof, nf));
    }
    EXPECT_EQ(leader->malformed(), 0u);
    EXPECT_EQ(follower->malformed(), 0u);
  }
}

TEST(CrossVendor, StatusAndStatsReportsBothWays) {
  const int domain = fresh_domain();
  for (const auto& [writer_vendor, reader_vendor] :
       {std::pair{kFastDds, kCycloneDds}, std::pair{kCycloneDds, kFastDds}}) {
    SCOPED_TRACE(std::string(writer_vendor) + " -> " + reader_vendor);
    auto wbus = make_bus(writer_vendor, BusOptions{domain, 8});
    auto rbus = make_bus(reader_vendor, BusOptions{domain, 8});
    std::mutex mu;
    std::vector<StatusReport> statuses;
    std::vector<ChannelStatsReport> stats;
    auto sr = rbus->status_reader([&](const StatusReport& r) {
      std::lock_guard<std::mutex> lock(mu);
      statuses.push_back(r);
    });
    auto tr = rbus->stats_reader([&](const ChannelStatsReport& r) {
      std::lock_guard<std::mutex> lock(mu);
      stats.push_back(r);
    });
    auto sw = wbus->status_writer();
    auto tw = wbus->stats_writer();
    StatusReport st;
    st.role = "follower-1234567";  // 16 characters: the bound of string<16>
    st.pair = 7;
    st.mode = kWireSafeHold;
    st.run_time_s = 1.25;
    st.coupling = 0.5;
    st.measured_delay_s = 0.1;
    st.tracking_error = 0.001;
    st.ticks = 1000;
    st.overruns = 2;
    st.rejected = 3;
    st.samples_received = 999;
    st.safe_hold_entries = 1;
    st.lost = 4;
    st.fault = 2;
    ChannelStatsReport cs;
    cs.pair = 7;
    cs.direction = 1;
    cs.received = 10;
    cs.forwarded = 9;
    cs.dropped = 1;
    cs.duplicated = 2;
    cs.upstream_lost = 3;
    cs.queue_depth = 4;
    cs.applied_delay_s = 0.25;
    cs.release_error_p50_us = 5;
    cs.release_error_p99_us = 50;
    cs.release_error_max_us = 500;
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    bool done = false;
    while (!done && std::chrono::steady_clock::now() < deadline) {
      EXPECT_TRUE(sw->publish(st));
      EXPECT_TRUE(tw->publish(cs));
      std::this_thread::sleep_for(50ms);
      std::lock_guard<std::mutex> lock(mu);
      done = !statuses.empty() && !stats.empty();
    }
    ASSERT_TRUE(done);
    std::lock_guard<std::mutex> lock(mu);
    const StatusReport& r = statuses.back();
    EXPECT_EQ(r.role, st.role);
    EXPECT_EQ(r.pair, st.pair);
    EXPECT_EQ(r.mode, st.mode);
    EXPECT_EQ(r.run_time_s, st.run_time_s);
    EXPECT_EQ(r.coupling, st.coupling);
    EXPECT_EQ(r.measured_delay_s, st.measured_delay_s);
    EXPECT_EQ(r.tracking_error, st.tracking_error);
    EXPECT_EQ(r.ticks, st.ticks);
    EXPECT_EQ(r.overruns, st.overruns);
    EXPECT_EQ(r.rejected, st.rejected);
    EXPECT_EQ(r.samples_received, st.samples_received);
    EXPECT_EQ(r.safe_hold_entries, st.safe_hold_entries);
    EXPECT_EQ(r.lost, st.lost);
    EXPECT_EQ(r.fault, st.fault);
    const ChannelStatsReport& c = stats.back();
    EXPECT_EQ(c.pair, cs.pair);
    EXPECT_EQ(c.direction, cs.direction);
    EXPECT_EQ(c.received, cs.received);
    EXPECT_EQ(c.forwarded, cs.forwarded);
    EXPECT_EQ(c.dropped, cs.dropped);
    EXPECT_EQ(c.duplicated, cs.duplicated);
    EXPECT_EQ(c.upstream_lost, cs.upstream_lost);
    EXPECT_EQ(c.queue_depth, cs.queue_depth);
    EXPECT_EQ(c.applied_delay_s, cs.applied_delay_s);
    EXPECT_EQ(c.release_error_p50_us, cs.release_error_p50_us);
    EXPECT_EQ(c.release_error_p99_us, cs.release_error_p99_us);
    EXPECT_EQ(c.release_error_max_us, cs.release_error_max_us);
  }
}

// Pairs share topics and are kept apart by partitions on either vendor: a Fast DDS writer of
// pair 2 never reaches a Cyclone reader of pair 1, while pair 1's own samples do.
TEST(CrossVendor, PartitionsKeepPairsApart) {
  const int domain = fresh_domain();
  auto mine = link(kFastDds, domain, true, 1);
  auto other = link(kFastDds, domain, true, 2);
  auto follower = link(kCycloneDds, domain, false, 1);
  WireState got;
  for (int i = 0; i < 200; ++i) other->publish(make_sample(2, kWireLeader, 100000 + i, 2, 0));
  ASSERT_TRUE(exchange(*mine, *follower, kWireLeader, 2, 0, got));
  for (int i = 0; i < 200; ++i) {
    other->publish(make_sample(2, kWireLeader, 100000 + i, 2, 0));
    std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(200ms);
  while (follower->take_next(got)) EXPECT_EQ(got.pair, 1u);
  EXPECT_EQ(follower->other_pair(), 0u);  // not even seen: another partition
}

// A raw Fast DDS writer (the generated type, not our backend, which clamps) sends q, qd and
// tau with 33 elements in sequence<double, 32>, interleaved with valid samples. The Fast DDS
// reader drops and counts every over-bound one; the Cyclone reader never delivers one.
TEST(OverBound, FastDdsWriterSampleIsRejectedAndCounted) {
  namespace dds = eprosima::fastdds::dds;
  const int domain = fresh_domain();
  auto fast_rx = link(kFastDds, domain, true, 3);  // loads the profile file first
  auto cyclone_rx = link(kCycloneDds, domain, true, 3);
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipant* p =
      factory->create_participant_with_profile(domain, kFastDdsParticipantProfile);
  ASSERT_NE(p, nullptr);
  dds::TypeSupport ts(new teleop_idl::StateSamplePubSubType());
  ASSERT_EQ(ts.register_type(p), eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  dds::Topic* topic =
      p->create_topic(kFollowerStateTopic, ts.get_type_name(), dds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(topic, nullptr);
  dds::PublisherQos pq = dds::PUBLISHER_QOS_DEFAULT;
  pq.partition().push_back(pair_partition(3).c_str());
  dds::Publisher* pub = p->create_publisher(pq);
  ASSERT_NE(pub, nullptr);
  dds::DataWriterQos wq = dds::DATAWRITER_QOS_DEFAULT;
  wq.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
  wq.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  wq.history().depth = 8;
  wq.data_sharing().off();
  dds::DataWriter* w = pub->create_datawriter(topic, wq);
  ASSERT_NE(w, nullptr);

  auto raw = [](std::int64_t seq, std::size_t n) {
    teleop_idl::StateSample m;
    m.pair(3);
    m.role(kWireFollower);
    m.session(77);
    m.seq(seq);
    m.q(std::vector<double>(n, 0.5));
    m.qd(std::vector<double>(n, 0.0));
    m.tau(std::vector<double>(n, 0.0));
    m.wave(std::vector<double>(n, 0.0));
    m.force(std::vector<double>(2, 1.0));
    return m;
  };
  // Until both readers take valid samples: then each has matched and data flows.
  std::int64_t seq = 0;
  bool fast_ok = false, cyclone_ok = false;
  WireState s;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (!(fast_ok && cyclone_ok) && std::chrono::steady_clock::now() < deadline) {
    auto m = raw(++seq, 2);
    w->write(&m);
    std::this_thread::sleep_for(2ms);
    while (fast_rx->take_next(s)) fast_ok = true;
    while (cyclone_rx->take_next(s)) cyclone_ok = true;
  }
  ASSERT_TRUE(fast_ok && cyclone_ok);
  const std::uint64_t fast_before = fast_rx->received(), cyclone_before = cyclone_rx->received();
  constexpr int kBad = 50;
  for (int i = 0; i < kBad; ++i) {
    auto bad = raw(++seq, kMaxJoints + 1);  // odd: over the bound
    ASSERT_TRUE(w->write(&bad));            // Fast DDS sends it: it checks no bound
    std::this_thread::sleep_for(1ms);
    auto good = raw(++seq, 2);
    ASSERT_TRUE(w->write(&good));
    std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(300ms);
  for (StateLink* l : {fast_rx.get(), cyclone_rx.get()}) {
    int valid = 0;
    while (l->take_next(s)) {
      EXPECT_LE(s.n_joints, kMaxJoints);
      EXPECT_EQ(s.n_joints, 2) << "seq " << s.seq;
      ++valid;
    }
    EXPECT_GE(valid, kBad - 5);  // best effort on loopback: allow a few losses
  }
  // Counted by the Fast DDS reader, not delivered to the endpoint; Cyclone drops them itself.
  EXPECT_GE(fast_rx->malformed(), static_cast<std::uint64_t>(kBad - 5));
  EXPECT_LE(fast_rx->malformed(), static_cast<std::uint64_t>(kBad));
  EXPECT_LE(fast_rx->received() - fast_before, static_cast<std::uint64_t>(kBad));
  EXPECT_LE(cyclone_rx->received() - cyclone_before, static_cast<std::uint64_t>(kBad));
  EXPECT_EQ(cyclone_rx->malformed(), 0u);
  p->delete_contained_entities();
  factory->delete_participant(p);
}

// The Fast DDS publish path (the tick's thread) and its receive path (the receive thread,
// through the handler that feeds the endpoint's mailbox) allocate nothing in steady state.
// The peers are Cyclone participants so that the samples cross real sockets (Fast DDS would
// deliver in-process between two of its own participants). Only the two threads' own
// allocations are counted: Fast DDS's discovery and event threads are not the loop.
TEST(FastDdsAllocations, PublishAndReceiveAllocateNothingInSteadyState) {
  const int domain = fresh_domain();
  std::shared_ptr<Bus> fast = make_bus(kFastDds, BusOptions{domain, 8});
  std::shared_ptr<Bus> cyc = make_bus(kCycloneDds, BusOptions{domain, 8});
  const std::string part = pair_partition(1);
  auto fast_w = fast->state_writer(kLeaderStateTopic, part);
  auto cyc_w = cyc->state_writer(kFollowerStateTopic, part);
  std::atomic<long> rx_count{0}, rx_allocations{0};
  std::atomic<bool> measuring{false};
  long rx_last = 0;
  bool rx_have_last = false;
  auto fast_r = fast->state_reader(kFollowerStateTopic, part, [&](const WireState&) {
    // On Fast DDS's receive thread: its allocations since the previous sample.
    if (measuring.load()) {
      if (rx_have_last) rx_allocations.fetch_add(t_allocations - rx_last);
      rx_last = t_allocations;
      rx_have_last = true;
      rx_count.fetch_add(1);
    }
  });
  std::atomic<long> cyc_rx{0};
  auto cyc_r = cyc->state_reader(kLeaderStateTopic, part, [&](const WireState&) { ++cyc_rx; });
  // Warm up until samples flow both ways (not a match: data).
  std::int64_t seq = 0;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  std::atomic<long> fast_rx_warm{0};
  while ((cyc_rx.load() < 200) && std::chrono::steady_clock::now() < deadline) {
    fast_w->publish(make_sample(1, kWireLeader, ++seq, 2, 2));
    cyc_w->publish(make_sample(1, kWireFollower, seq, 2, 2));
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_GE(cyc_rx.load(), 200);
  constexpr int kN = 2000;
  g_counting = true;
  measuring = true;
  long tx_allocations = 0;
  int refused = 0;
  for (int i = 0; i < kN; ++i) {
    const WireState s = make_sample(1, kWireLeader, ++seq, 2, 2);
    const long before = t_allocations;
    if (!fast_w->publish(s)) ++refused;
    tx_allocations += t_allocations - before;  // Fast DDS's write only
    cyc_w->publish(make_sample(1, kWireFollower, seq, 2, 2));
    std::this_thread::sleep_for(500us);
  }
  std::this_thread::sleep_for(100ms);
  measuring = false;
  g_counting = false;
  EXPECT_EQ(refused, 0);
  EXPECT_EQ(tx_allocations, 0) << "Fast DDS publish() allocated over " << kN << " samples";
  ASSERT_GT(rx_count.load(), kN / 2) << "too few samples reached the Fast DDS reader";
  EXPECT_EQ(rx_allocations.load(), 0)
      << "Fast DDS's receive thread allocated over " << rx_count.load() << " samples";
}

// Pair readers (a key filter each) come and go while two writers of another participant publish
// without pause, as at the start and the end of every run: the endpoints leave while the
// channel still releases the tail, the channel stops its readers while the endpoints may still
// publish (docs/transport.md, "The pitfalls and how the project handles them", Teardown). Fast
// DDS 2.9's writer-side filtering, used when the writer's participant knows the filter class (every
// program's has a pair reader), adds and removes a remote reader's filter on the discovery thread
// without the lock under which write() walks the filters: with it, this test died in its first
// round (SIGSEGV in ContentFilterInfo::cdr_serialize under DataWriter::write, the channel's crash
// in CI). Intraprocess delivery is off, so that Fast DDS treats the two participants of this
// process as it treats two processes (it never filters on the writer's side for local readers).
// Every reader must receive its pair's samples and drop (and count) those of another pair that the
// second writer sends into its partition: the key filter runs on the reader's side.
class IntraprocessOff {
 public:
  using Settings = eprosima::fastrtps::LibrarySettingsAttributes;
  using Profiles = eprosima::fastrtps::xmlparser::XMLProfileManager;
  IntraprocessOff() : saved_(Profiles::library_settings()) {
    Settings off = saved_;
    off.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    Profiles::library_settings(off);
  }
  ~IntraprocessOff() { Profiles::library_settings(saved_); }
  IntraprocessOff(const IntraprocessOff&) = delete;
  IntraprocessOff& operator=(const IntraprocessOff&) = delete;

 private:
  Settings saved_;
};

TEST(FastDdsTeardown, FilteredReadersComeAndGoWhileWritersPublish) {
  const int domain = fresh_domain();
  constexpr std::uint32_t kPair = 5;
  const std::string part = pair_partition(kPair);
  IntraprocessOff off;
  std::shared_ptr<Bus> tx = make_bus(kFastDds, BusOptions{domain, 8});
  std::shared_ptr<Bus> rx = make_bus(kFastDds, BusOptions{domain, 8});
  // The writers' participant knows the filter class, as every program's does.
  auto own = tx->pair_state_reader(kFollowerStateTopic, part, kPair, [](const WireState&) {});
  std::atomic<bool> stop{false};
  std::atomic<long> published{0};
  std::vector<std::unique_ptr<StateWriter>> writers;
  std::vector<std::thread> threads;
  for (int k = 0; k < 2; ++k) writers.push_back(tx->state_writer(kLeaderStateTopic, part));
  for (std::uint32_t k = 0; k < writers.size(); ++k)
    threads.emplace_back([&, w = writers[k].get(), pair = kPair + k] {
      std::int64_t seq = 0;
      while (!stop.load()) {
        w->publish(make_sample(pair, kWireLeader, ++seq, 2, 0));
        published.fetch_add(1, std::memory_order_relaxed);
        if (seq % 64 == 0) std::this_thread::sleep_for(50us);  // the socket buffers drain
      }
    });
  constexpr int kRounds = 30, kReaders = 4;
  int served = 0, filtered = 0;
  std::atomic<long> wrong{0};
  for (int round = 0; round < kRounds; ++round) {
    std::array<std::atomic<long>, kReaders> got{};
    std::vector<std::unique_ptr<Subscription>> readers;
    for (int i = 0; i < kReaders; ++i)
      readers.push_back(rx->pair_state_reader(kLeaderStateTopic, part, kPair,
                                              [&got, &wrong, i](const WireState& s) {
                                                if (s.pair == kPair)
                                                  ++got[i];
                                                else
                                                  ++wrong;
                                              }));
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    const auto all_served = [&] {
      return std::all_of(got.begin(), got.end(), [](const auto& n) { return n.load() > 0; });
    };
    const auto all_filtered = [&] {
      return std::all_of(readers.begin(), readers.end(),
                         [](const auto& r) { return r->foreign_keys() > 0; });
    };
    while (!(all_served() && all_filtered()) && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(1ms);
    if (all_served()) ++served;
    if (all_filtered()) ++filtered;
    readers.clear();  // they leave while the writers publish
  }
  stop = true;
  for (auto& t : threads) t.join();
  EXPECT_EQ(served, kRounds) << "rounds in which every new reader received samples";
  EXPECT_EQ(filtered, kRounds) << "rounds in which every new reader dropped the other pair";
  EXPECT_EQ(wrong.load(), 0) << "samples of the other pair delivered";
  EXPECT_GT(published.load(), 0);
}

}  // namespace
