// runtime::promote_threads: the threads with a given name switch to SCHED_FIFO, the others
// keep their policy (it is how the programs make Cyclone's receive threads real-time); and
// --cpus: parse_cpu_list and set_cpu_affinity.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

#include "teleop/runtime/program.hpp"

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

TEST(PromoteThreads, OnlyTheNamedThreadsBecomeRealTime) {
  NamedThread wanted("tlp-wanted"), other("tlp-other");
  EXPECT_EQ(teleop::runtime::promote_threads("test", {"tlp-wanted"}, 0, true), 0)
      << "priority 0 means off";
  EXPECT_EQ(sched_getscheduler(wanted.tid), SCHED_OTHER);
  const int n = teleop::runtime::promote_threads("test", {"tlp-wanted", "tlp-none"}, 1, true);
  if (n == 0 && geteuid() != 0) GTEST_SKIP() << "SCHED_FIFO needs root or CAP_SYS_NICE";
  EXPECT_EQ(n, 1);
  EXPECT_EQ(sched_getscheduler(wanted.tid), SCHED_FIFO);
  sched_param sp{};
  ASSERT_EQ(sched_getparam(wanted.tid, &sp), 0);
  EXPECT_EQ(sp.sched_priority, 1);
  EXPECT_EQ(sched_getscheduler(other.tid), SCHED_OTHER);
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER) << "the calling thread is not named so";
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
    EXPECT_THROW(parse_cpu_list(bad), std::invalid_argument) << "'" << bad << "'";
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
