// "Allocate once per resolution, not per frame" (STYLE.md), checked by
// counting every operator new of this test binary while a warm workspace
// processes frames. (cv::Mat buffers come from cv::fastMalloc, not operator
// new: WorkspaceIsReusedWithoutReallocation checks those by pointer.)
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <functional>
#include <new>

#include "../testing/counting_new.h"
#include "raven/cluster/histogram_zoom.h"
#include "raven/cluster/window_fit.h"
#include "synthetic_scene.h"

using raven::testing::g_allocations;
using raven::testing::g_counting;

namespace raven {
namespace {

long AllocationsDuring(const std::function<void()>& work) {
  g_allocations = 0;
  g_counting = true;
  work();
  g_counting = false;
  return g_allocations.load();
}

TEST(HistogramZoomAllocation, AWarmWorkspaceAllocatesNothingPerFrame) {
  const cv::Size size(160, 120);
  std::vector<testing::SyntheticScene> frames;
  for (uint32_t seed = 1; seed <= 8; ++seed) frames.push_back(testing::MakeRandomScene(size, seed));
  for (const OverlapMerge merge :
       {OverlapMerge::kUnion, OverlapMerge::kKeepLargest, OverlapMerge::kNone}) {
    HistogramZoomOptions options;
    options.merge = merge;
    HistogramZoomWorkspace workspace;
    HistogramZoomResult result;
    for (const auto& f : frames) HistogramZoom(f.features, size, options, workspace, result);
    int windows = 0;
    const long allocations = AllocationsDuring([&] {
      for (int pass = 0; pass < 2; ++pass)
        for (const auto& f : frames) {
          HistogramZoom(f.features, size, options, workspace, result);
          windows += static_cast<int>(result.windows.size());
        }
    });
    EXPECT_EQ(allocations, 0) << OverlapMergeName(merge);
    EXPECT_GT(windows, 0);
  }
  // The counter works: the convenience overload allocates its workspace.
  EXPECT_GT(
      AllocationsDuring([&] { HistogramZoom(frames[0].features, size, HistogramZoomOptions{}); }),
      0);
}

TEST(FuseWindowsByRangeAllocation, NothingWhenTheOutputHasCapacity) {
  std::vector<RangedWindow> in(6), out;
  for (int i = 0; i < 6; ++i) {
    in[i].rect = cv::Rect(10 * i, 0, 10, 10);
    in[i].disparity_px = i < 3 ? 5.0 : 9.0;
  }
  FuseWindowsByRange(in, FuseOptions{}, out);  // warm: out gets capacity
  int fusions = 0;
  EXPECT_EQ(AllocationsDuring([&] { fusions = FuseWindowsByRange(in, FuseOptions{}, out); }), 0);
  EXPECT_EQ(fusions, 4);
}

TEST(WindowFitAllocation, AWarmWorkspaceAllocatesNothingPerFrame) {
  // Frames of coloured squares on noise, windows on and off them.
  cv::Mat image(120, 160, CV_8UC3);
  cv::randu(image, cv::Scalar::all(60), cv::Scalar::all(90));
  for (int k = 0; k < 6; ++k)
    image(cv::Rect(10 + 24 * k, 20 + 10 * k, 6 + 2 * k, 6 + k)).setTo(cv::Scalar(30, 30, 220));
  std::vector<cv::Rect> start;
  for (int k = 0; k < 6; ++k) start.emplace_back(8 + 24 * k, 18 + 10 * k, 6, 6);
  start.emplace_back(0, 0, 6, 6);
  std::vector<cv::Rect> windows = start;
  std::vector<WindowFit> fits;
  WindowFitWorkspace workspace;
  FitWindowsToColourRegions(image, windows, {}, fits, workspace);  // warm
  int fitted = 0;
  const long allocations = AllocationsDuring([&] {
    for (int pass = 0; pass < 3; ++pass) {
      windows = start;  // same size: no reallocation
      FitWindowsToColourRegions(image, windows, {}, fits, workspace);
      for (const WindowFit& f : fits) fitted += f.status == WindowFitStatus::kFitted;
    }
  });
  EXPECT_EQ(allocations, 0);
  EXPECT_GE(fitted, 3 * 4);  // most squares fitted: the test measures the warm path
}

}  // namespace
}  // namespace raven
