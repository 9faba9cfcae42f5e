// Counts global operator new calls while raven::testing::g_counting is set:
// the "no allocation per frame once warm" checks (STYLE.md). Replaces the
// global allocation functions, so include it in exactly ONE source file of a
// test binary.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace raven::testing {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};
}  // namespace raven::testing

// Replaceable global allocation functions (counting only while enabled).
// GCC, once it inlines these, takes the free() of memory that this
// operator new got from malloc() for a mismatched deallocation.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (raven::testing::g_counting.load(std::memory_order_relaxed))
    raven::testing::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
