#include "teleop/runtime/clock.hpp"

#include <cerrno>
#include <cstdint>
#include <ctime>

namespace teleop::runtime {
namespace {

std::int64_t clock_ns(clockid_t c) noexcept {
  timespec ts{};
  clock_gettime(c, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

std::int64_t monotonic_ns() noexcept { return clock_ns(CLOCK_MONOTONIC); }
std::int64_t realtime_ns() noexcept { return clock_ns(CLOCK_REALTIME); }

void sleep_until_monotonic(std::int64_t t_ns, const std::atomic<bool>* stop) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (stop && stop->load(std::memory_order_relaxed)) return;
  }
}

std::int64_t wake_at_deadline(std::int64_t deadline_ns, std::int64_t spin_ns) noexcept {
  if (spin_ns > 0) {
    sleep_until_monotonic(deadline_ns - spin_ns);
    while (monotonic_ns() < deadline_ns) {
    }
  } else {
    sleep_until_monotonic(deadline_ns);
  }
  return monotonic_ns();
}

std::int64_t monotonic_from_realtime(std::int64_t realtime_ns_value) noexcept {
  // Read the two clocks back to back, taking the pair with the smallest gap between two
  // monotonic reads around the realtime read: the offset is good to well below 1 µs.
  std::int64_t best_gap = INT64_MAX, offset = 0;
  for (int i = 0; i < 5; ++i) {
    const std::int64_t m0 = monotonic_ns();
    const std::int64_t r = realtime_ns();
    const std::int64_t m1 = monotonic_ns();
    if (m1 - m0 < best_gap) {
      best_gap = m1 - m0;
      offset = r - (m0 + (m1 - m0) / 2);
    }
  }
  return realtime_ns_value - offset;
}

}  // namespace teleop::runtime
