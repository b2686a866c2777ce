// sleep_floor: the platform's wake-up floor for bench/runtime_bench.sh — the lateness of an
// absolute CLOCK_MONOTONIC clock_nanosleep loop at 1 kHz with the endpoints' real-time
// settings (timer slack 1 ns, mlockall and SCHED_FIFO), and nothing else: no DDS, no work.
// The endpoints' loop jitter is compared with it, measured at the same time.
//   sleep_floor [SECONDS=10] [PRIORITY=80]     (priority 0: the normal policy)
// Prints one JSON line: {"count", "priority", "p50", "p99", "p999", "max"} (µs); exit 2 on
// bad arguments.

#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace {

long long now_ns() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<long long>(t.tv_sec) * 1'000'000'000LL + t.tv_nsec;
}

bool parse(const char* text, double lo, double hi, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0' && out >= lo && out <= hi;
}

}  // namespace

int main(int argc, char** argv) {
  double duration = 10.0, priority = 80.0;
  if (argc > 3 || (argc > 1 && !parse(argv[1], 0.001, 86400.0, duration)) ||
      (argc > 2 && !parse(argv[2], 0.0, 99.0, priority))) {
    std::fprintf(stderr, "usage: sleep_floor [SECONDS in (0, 86400]] [PRIORITY 0..99]\n");
    return 2;
  }
  const int prio = static_cast<int>(priority);
  prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (prio > 0) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) std::perror("sleep_floor: mlockall");
    sched_param sp{};
    sp.sched_priority = prio;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) std::perror("sleep_floor: SCHED_FIFO");
  }
  const auto n = static_cast<std::size_t>(std::max(1.0, duration * 1000.0));
  std::vector<double> late(n);  // µs, allocated and touched before the loop
  const long long t0 = now_ns() + 1'000'000;
  for (std::size_t k = 0; k < n; ++k) {
    const long long d = t0 + static_cast<long long>(k) * 1'000'000LL;
    const timespec ts{static_cast<time_t>(d / 1'000'000'000LL),
                      static_cast<long>(d % 1'000'000'000LL)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
    }
    late[k] = static_cast<double>(now_ns() - d) * 1e-3;
  }
  std::sort(late.begin(), late.end());
  auto q = [&](double p) { return late[static_cast<std::size_t>(p * static_cast<double>(n - 1))]; };
  std::printf(
      "{\"count\": %zu, \"priority\": %d, \"p50\": %.1f, \"p99\": %.1f, \"p999\": %.1f, "
      "\"max\": %.1f}\n",
      n, prio, q(0.5), q(0.99), q(0.999), late.back());
  return 0;
}
