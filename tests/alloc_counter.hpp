#pragma once
// Counts calls to the global operator new while g_counting is set: the allocation-free
// checks of the tick and the relay path. Replaces the global operator new/delete, so
// include it in exactly one source file of a test binary.

#include <atomic>
#include <cstdlib>
#include <new>

namespace teleop::testing {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
}  // namespace teleop::testing

// GCC 12 flags free() on memory from a replaced operator new; both sides are ours here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

void* operator new(std::size_t n) {
  if (teleop::testing::g_counting.load(std::memory_order_relaxed))
    teleop::testing::g_allocations.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
