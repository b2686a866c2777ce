#pragma once
// Counts heap allocations while g_counting is set: the allocation-free checks of the tick
// and the relay path. It interposes glibc's malloc family (Eigen allocates with malloc,
// not operator new) and replaces the global operator new/delete on top of it, so include
// it in exactly one source file of a test binary.

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace teleop::testing {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
// The calling thread's share of g_allocations: for checks that must tell one thread's
// allocations (a tick, a transport's receive thread) from the middleware's other threads.
inline thread_local long t_allocations = 0;
inline void count_allocation() noexcept {
  if (g_counting.load(std::memory_order_relaxed)) {
    g_allocations.fetch_add(1);
    ++t_allocations;
  }
}
}  // namespace teleop::testing

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
// Under ASan or TSan (scripts/test --sanitize) the sanitizer owns the heap: interposing
// glibc's malloc would hand its free() pointers it never made. Its allocator calls hooks
// on every allocation instead, operator new included, so the checks count the same.
// From <sanitizer/allocator_interface.h>, which clang ships and g++ does not.
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t),
    void (*free_hook)(const volatile void*));
namespace teleop::testing {
inline void on_sanitizer_malloc(const volatile void*, std::size_t) { count_allocation(); }
inline void on_sanitizer_free(const volatile void*) {}
inline const int g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(on_sanitizer_malloc, on_sanitizer_free);
}  // namespace teleop::testing
#else
// glibc's own entry points, which the interposed functions forward to.
// They are declared noexcept like glibc's own (__THROW).
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  teleop::testing::count_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  teleop::testing::count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) noexcept {
  teleop::testing::count_allocation();
  return __libc_realloc(p, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) noexcept {
  teleop::testing::count_allocation();
  void* p = __libc_memalign(align, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t align, std::size_t n) noexcept {
  teleop::testing::count_allocation();
  return __libc_memalign(align, n);
}
void* memalign(std::size_t align, std::size_t n) noexcept {
  teleop::testing::count_allocation();
  return __libc_memalign(align, n);
}
}

// GCC 12 flags free() on memory from a replaced operator new; both sides are ours here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// operator new goes through the counted malloc above: one count per allocation.
void* operator new(std::size_t n) {
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif  // sanitizers
