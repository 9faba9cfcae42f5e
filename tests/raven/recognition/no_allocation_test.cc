// "Allocate once per resolution, not per frame" (STYLE.md): a warm
// ObjectRecognizer labels objects without a single operator new (the API
// the pipeline calls per detection). Counted by replacing operator new for
// this test binary; it counts only while asked to.
#include <atomic>
#include <cstdlib>
#include <functional>
#include <new>

#include <gtest/gtest.h>

#include "raven/recognition/object_recognizer.h"
#include "recognition_test_util.h"

namespace {

std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};

}  // namespace

// Every replaceable form, so that no block is allocated by one allocator and
// freed by another (AddressSanitizer checks that): std::stable_sort's
// temporary buffer, for one, uses the nothrow form.
namespace {
void* Allocate(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return std::malloc(size == 0 ? 1 : size);
}
void* AllocateAligned(std::size_t size, std::align_val_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  const std::size_t a = static_cast<std::size_t>(align);
  return std::aligned_alloc(a, (size + a - 1) / a * a);
}
}  // namespace

// GCC, once it inlines these, takes the free() of memory that this
// operator new got from malloc() for a mismatched deallocation.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  if (void* p = Allocate(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  if (void* p = Allocate(size)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return Allocate(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return Allocate(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  if (void* p = AllocateAligned(size, align)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) {
  if (void* p = AllocateAligned(size, align)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace raven::recognition {
namespace {

long AllocationsDuring(const std::function<void()>& work) {
  g_allocations = 0;
  g_counting = true;
  work();
  g_counting = false;
  return g_allocations.load();
}

TEST(RecognizerAllocation, AWarmRecognizerAllocatesNothingPerObject) {
  const ObjectLibrary lib = BuildLibrary(testing::ShapeViews(5));
  std::vector<cv::Mat> objects;
  for (const char* label : {"bar", "checker", "disc", "flat"})
    for (int size : {3, 9, 14, 30}) objects.push_back(testing::DrawShape(label, size, size));
  for (const ThresholdMode mode : {ThresholdMode::kSingle, ThresholdMode::kPerScale}) {
    RecognizerOptions options;
    options.mode = mode;
    ObjectRecognizer recognizer(lib, options);
    Recognition r;
    for (const cv::Mat& o : objects) recognizer.Recognize(o, cv::Rect(0, 0, o.cols, o.rows), r);  // warm
    int labelled = 0;
    const long allocations = AllocationsDuring([&] {
      for (int pass = 0; pass < 3; ++pass)
        for (const cv::Mat& o : objects) {
          recognizer.Recognize(o, cv::Rect(0, 0, o.cols, o.rows), r);
          labelled += r.label_index >= 0;
          // Smaller boxes than the largest seen also reuse the buffers.
          recognizer.Recognize(o, cv::Rect(0, 0, (o.cols + 1) / 2, (o.rows + 1) / 2), r);
        }
    });
    EXPECT_EQ(allocations, 0) << ThresholdModeName(mode);
    EXPECT_GT(labelled, 0);
  }
  // The counter works.
  EXPECT_GT(AllocationsDuring([&] { ObjectRecognizer fresh(lib); }), 0);
}

}  // namespace
}  // namespace raven::recognition
