// runtime::promote_threads: the threads with a given name switch to SCHED_FIFO, the others
// keep their policy (it is how the programs make Cyclone's receive threads real-time); and
// --cpus: parse_cpu_list and set_cpu_affinity.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "teleop/runtime/program.hpp"
#include "teleop/util/error.hpp"

namespace {

struct NamedThread {
  explicit NamedThread(const char* name) {
    t = std::thread([this, name] {
      pthread_setname_np(pthread_self(), name);
      tid = static_cast<pid_t>(syscall(SYS_gettid));
      ready = true;
      while (!stop) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    while (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~NamedThread() {
    stop = true;
    t.join();
  }
  std::atomic<bool> ready{false}, stop{false};
  std::atomic<pid_t> tid{0};
  std::thread t;
};

/// Whether this system lets a thread of this process switch to SCHED_FIFO 1, tried on a
/// thread of its own (root is not enough: a container's cgroup may have no real-time budget);
/// the reason when refused.
std::string sched_fifo_refused() {
  std::string reason;
  std::thread([&] {
    sched_param sp{};
    sp.sched_priority = 1;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0)
      reason = std::string("SCHED_FIFO is refused here: ") + std::strerror(errno) +
               " (needs root or CAP_SYS_NICE, and a real-time budget in this cgroup)";
  }).join();
  return reason;
}

TEST(PromoteThreads, OnlyTheNamedThreadsBecomeRealTime) {
  NamedThread wanted("tlp-wanted"), other("tlp-other");
  EXPECT_EQ(teleop::runtime::promote_threads("test", {"tlp-wanted"}, 0, true), 0)
      << "priority 0 means off";
  EXPECT_EQ(sched_getscheduler(wanted.tid), SCHED_OTHER);
  const std::string refused = sched_fifo_refused();
  const int n = teleop::runtime::promote_threads("test", {"tlp-wanted", "tlp-none"}, 1, true);
  if (!refused.empty()) {
    // The fallback: nothing promoted, every thread keeps the normal policy, no exception.
    EXPECT_EQ(n, 0);
    EXPECT_EQ(sched_getscheduler(wanted.tid), SCHED_OTHER);
    EXPECT_EQ(sched_getscheduler(other.tid), SCHED_OTHER);
    GTEST_SKIP() << refused << "; tested only that nothing was promoted";
  }
  EXPECT_EQ(n, 1);
  EXPECT_EQ(sched_getscheduler(wanted.tid), SCHED_FIFO);
  sched_param sp{};
  ASSERT_EQ(sched_getparam(wanted.tid, &sp), 0);
  EXPECT_EQ(sp.sched_priority, 1);
  EXPECT_EQ(sched_getscheduler(other.tid), SCHED_OTHER);
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER) << "the calling thread is not named so";
}

// enter_realtime reports what it obtained, as the programs' <role>.json "realtime" says: on
// a thread of its own, so that the test binary's threads keep their policy.
TEST(EnterRealtime, ReportsWhatTheSystemGranted) {
  const std::string refused = sched_fifo_refused();
  teleop::runtime::RealtimeStatus st;
  int policy = -1;
  std::thread([&] {
    st = teleop::runtime::enter_realtime("test", 1, true);
    policy = sched_getscheduler(0);
  }).join();
  munlockall();
  EXPECT_EQ(st.requested_priority, 1);
  EXPECT_EQ(st.sched_fifo, refused.empty()) << refused;
  EXPECT_EQ(policy, st.sched_fifo ? SCHED_FIFO : SCHED_OTHER);
  EXPECT_EQ(st.sched_fifo_error.empty(), st.sched_fifo);
  EXPECT_EQ(st.memory_lock_error.empty(), st.memory_locked);
  const nlohmann::json j = teleop::runtime::realtime_json(st);
  EXPECT_EQ(j.at("sched_fifo").get<bool>(), st.sched_fifo);
  EXPECT_EQ(j.at("memory_locked").get<bool>(), st.memory_locked);
  EXPECT_EQ(j.at("sched_fifo_error").is_null(), st.sched_fifo);
  EXPECT_EQ(j.at("memory_lock_error").is_null(), st.memory_locked);

  const teleop::runtime::RealtimeStatus off = teleop::runtime::enter_realtime("test", 0, true);
  EXPECT_FALSE(off.sched_fifo);
  EXPECT_FALSE(off.memory_locked);
  EXPECT_EQ(teleop::runtime::realtime_json(off).at("sched_fifo_error"),
            "not requested (--rt-priority 0)");
}

}  // namespace

// --cpus: the list syntax of taskset -c, and the mask reaching threads created afterwards.
namespace {

TEST(ReceivePriority, TheLoopsUnlessGiven) {
  using teleop::runtime::receive_priority;
  EXPECT_EQ(receive_priority(80, -1), 80);
  EXPECT_EQ(receive_priority(0, -1), 0) << "no real time for the loop, none for them";
  EXPECT_EQ(receive_priority(80, 81), 81);
  EXPECT_EQ(receive_priority(80, 0), 0);
}

TEST(CpuList, ParsesSinglesRangesAndLists) {
  using teleop::runtime::parse_cpu_list;
  EXPECT_EQ(parse_cpu_list("0"), (std::vector<int>{0}));
  EXPECT_EQ(parse_cpu_list("0-2"), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(parse_cpu_list("3,0-1,1"), (std::vector<int>{0, 1, 3})) << "sorted, no repeats";
  EXPECT_EQ(parse_cpu_list("5-5"), (std::vector<int>{5}));
}

TEST(CpuList, RejectsWhatTasksetWouldNot) {
  using teleop::runtime::parse_cpu_list;
  for (const char* bad :
       {"", ",", "0,", ",1", "a", "1-", "-1", "2-1", "0 1", "1.5", "99999", "0-99999"}) {
    EXPECT_THROW(parse_cpu_list(bad), teleop::InputError) << "'" << bad << "'";
  }
}

cpu_set_t affinity_of_this_thread() {
  cpu_set_t set;
  CPU_ZERO(&set);
  EXPECT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  return set;
}

TEST(CpuAffinity, ThreadsStartedAfterwardsInheritTheMask) {
  const cpu_set_t before = affinity_of_this_thread();
  int first = -1;
  for (int c = 0; c < CPU_SETSIZE && first < 0; ++c)
    if (CPU_ISSET(c, &before)) first = c;
  ASSERT_GE(first, 0);
  // Run in a thread of its own, so the test binary's main thread keeps its mask.
  std::thread([&] {
    teleop::runtime::set_cpu_affinity({first});
    cpu_set_t child{};
    std::thread([&] { child = affinity_of_this_thread(); }).join();
    EXPECT_EQ(CPU_COUNT(&child), 1);
    EXPECT_TRUE(CPU_ISSET(first, &child));
  }).join();
  const cpu_set_t after = affinity_of_this_thread();
  EXPECT_TRUE(CPU_EQUAL(&before, &after));
}

TEST(CpuAffinity, NoOnlineCpuIsAnError) {
  std::thread([] {
    // CPU_SETSIZE - 1 (1023) is not a CPU of any machine this runs on.
    EXPECT_THROW(teleop::runtime::set_cpu_affinity({CPU_SETSIZE - 1}), std::system_error);
  }).join();
}

}  // namespace
