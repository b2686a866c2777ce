#pragma once

// The clocks of the real-time loops (docs/runtime.md): CLOCK_MONOTONIC for the tick
// schedule, CLOCK_REALTIME for the wire's time stamps and --start-at, and the absolute sleep.
// No allocation, no lock, no throw: callable in the tick.

#include <atomic>
#include <cstdint>

namespace teleop::runtime {

std::int64_t monotonic_ns() noexcept;
std::int64_t realtime_ns() noexcept;
/// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until t (retried on EINTR unless stop).
void sleep_until_monotonic(std::int64_t t_ns, const std::atomic<bool>* stop = nullptr) noexcept;
/// A loop's wait for its absolute deadline (CLOCK_MONOTONIC ns): sleeps to it, or with
/// spin_ns > 0 to spin_ns before it and busy-waits the rest; returns the time it woke.
std::int64_t wake_at_deadline(std::int64_t deadline_ns, std::int64_t spin_ns) noexcept;
/// The monotonic time that corresponds to the CLOCK_REALTIME epoch time start_at_ns.
std::int64_t monotonic_from_realtime(std::int64_t realtime_ns_value) noexcept;

}  // namespace teleop::runtime
