// "Allocate once per resolution, not per frame" (STYLE.md): a warm matcher's
// Compute makes no heap allocation through operator new (the std::vector
// buffers of the kernels, the worker pool's tasks). cv::Mat buffers are
// covered by DenseMatcher.WarmComputeReusesBuffersAndRepeats.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "raven/dense/dense_matcher.h"
#include "synthetic_stereo.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

// GCC (-O1 and up, when it inlines these) mistakes the free() of memory
// that this operator new got from malloc() for a mismatched deallocation.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace raven::dense {
namespace {

TEST(DenseMatcher, WarmComputeDoesNotAllocate) {
  const testing::SyntheticPair p = testing::MakePlanes(211, 97, 6.0, 19.0, cv::Rect(70, 20, 60, 40), 13);
  for (int threads : {1, 2}) {
    for (int paths : {4, 8}) {
      DenseOptions o;
      o.max_disparity = 63;
      o.threads = threads;
      o.paths = paths;
      DenseMatcher matcher(o);
      DenseResult result;
      g_allocations = 0;
      g_counting = true;
      matcher.Compute(p.left, p.right, result);  // cold: allocates its buffers
      g_counting = false;
      EXPECT_GT(g_allocations.load(), 10);  // the counter sees them
      g_allocations = 0;
      g_counting = true;
      matcher.Compute(p.left, p.right, result);
      matcher.Compute(p.left, p.right, result);
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0) << threads << " threads, " << paths << " paths";
    }
  }
}

}  // namespace
}  // namespace raven::dense
