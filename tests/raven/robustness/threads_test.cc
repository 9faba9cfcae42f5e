// The threaded parts, small enough for ThreadSanitizer in CI (issue 10;
// scripts/test.sh builds this target in build-tsan and runs it there): the
// dense matcher's worker pool under many short runs, exceptions from
// workers, pools made and destroyed in a loop, and the matcher itself
// (strips written by several threads) compared with a one-thread run.
#include <algorithm>
#include <atomic>
#include <limits>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "raven/dense/dense_matcher.h"
#include "raven/dense/worker_pool.h"

namespace raven::dense {
namespace {

TEST(WorkerPoolThreads, ManyRunsSeeEveryIndexOnceAndTheirWrites) {
  WorkerPool pool(4);
  std::vector<int> slots(static_cast<size_t>(pool.size()), 0);  // one per index: no race by design
  long total = 0;
  for (int run = 0; run < 2000; ++run) {
    pool.Run([&](int index) { slots[static_cast<size_t>(index)] += index + 1; });
    // The caller reads what the workers wrote: Run() must order it.
    for (int v : slots) total += v;
    std::fill(slots.begin(), slots.end(), 0);
  }
  EXPECT_EQ(total, 2000L * (1 + 2 + 3 + 4));
}

TEST(WorkerPoolThreads, WorkerExceptionsReachTheCallerAndThePoolGoesOn) {
  WorkerPool pool(3);
  for (int run = 0; run < 200; ++run) {
    EXPECT_THROW(pool.Run([&](int index) {
      if (index == run % 3) throw std::runtime_error("worker failed");
    }),
                 std::runtime_error);
    std::atomic<int> calls{0};
    pool.Run([&](int) { calls.fetch_add(1, std::memory_order_relaxed); });
    EXPECT_EQ(calls.load(), 3);
  }
}

TEST(WorkerPoolThreads, PoolsStartAndStopCleanly) {
  for (int i = 0; i < 100; ++i) {
    WorkerPool pool(1 + i % 5);
    if (i % 2) pool.Run([](int) {});
    // Destroyed right away, sometimes without ever running.
  }
  EXPECT_THROW(WorkerPool(0), std::invalid_argument);
}

TEST(DenseMatcherThreads, StripsFromSeveralThreadsMatchOneThread) {
  cv::Mat right(48, 96, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(right, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(right, right, cv::Size(3, 3), 0);
  cv::Mat left(right.size(), CV_8UC3, cv::Scalar::all(0));
  right(cv::Rect(0, 0, right.cols - 5, right.rows)).copyTo(left(cv::Rect(5, 0, right.cols - 5, right.rows)));

  DenseOptions one;
  one.max_disparity = 15;
  one.threads = 1;
  DenseOptions four = one;
  four.threads = 4;
  DenseMatcher single(one), multi(four);
  const DenseResult expected = single.Compute(left, right);
  DenseResult result;
  for (int frame = 0; frame < 5; ++frame) {
    multi.Compute(left, right, result);
    ASSERT_EQ(cv::norm(result.status, expected.status, cv::NORM_INF), 0) << "frame " << frame;
    cv::Mat a = result.disparity_px.clone(), b = expected.disparity_px.clone();
    cv::patchNaNs(a, -1);
    cv::patchNaNs(b, -1);
    a.setTo(-2, a == std::numeric_limits<float>::infinity());
    b.setTo(-2, b == std::numeric_limits<float>::infinity());
    ASSERT_EQ(cv::norm(a, b, cv::NORM_INF), 0) << "frame " << frame;
  }
}

}  // namespace
}  // namespace raven::dense
