// runtime::promote_threads: the threads with a given name switch to SCHED_FIFO, the others
// keep their policy (it is how the programs make Cyclone's receive threads real-time).
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <thread>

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
