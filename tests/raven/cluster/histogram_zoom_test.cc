#include "raven/cluster/histogram_zoom.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <stdexcept>
#include <string>

#include "cluster_matchers.h"

namespace raven {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using testing::RectNear;
using ::testing::SizeIs;
using testing::SyntheticFeatures;
using ::testing::ThrowsMessage;

const cv::Size kQqvga(160, 120);  // the thesis's frame size

std::vector<cv::Rect> Rects(const std::vector<ZoomWindow>& windows) {
  std::vector<cv::Rect> rects;
  for (const ZoomWindow& w : windows) rects.push_back(w.rect);
  return rects;
}

// ---- Options -----------------------------------------------------------

TEST(HistogramZoomOptions, DefaultsAreValidAndForImageWidthScalesThePixelFields) {
  EXPECT_EQ(HistogramZoomOptions{}.Check(), "");
  const HistogramZoomOptions qqvga = HistogramZoomOptions::ForImageWidth(160);
  EXPECT_EQ(qqvga.bin_px, 16);
  EXPECT_EQ(qqvga.edge_band_px, 2);
  EXPECT_EQ(qqvga.shrink_step_px, 1);
  const HistogramZoomOptions hd = HistogramZoomOptions::ForImageWidth(1280);
  EXPECT_EQ(hd.bin_px, 128);
  EXPECT_EQ(hd.edge_band_px, 16);
  EXPECT_EQ(hd.shrink_step_px, 8);
  EXPECT_EQ(hd.min_window_px, 4);  // a pixel quantity: not scaled
  EXPECT_DOUBLE_EQ(hd.bin_threshold_per_px, HistogramZoomOptions{}.bin_threshold_per_px);
  EXPECT_EQ(hd.Check(), "");
  const HistogramZoomOptions tiny = HistogramZoomOptions::ForImageWidth(8);
  EXPECT_EQ(tiny.Check(), "");
  EXPECT_GE(tiny.bin_px, 2);
  EXPECT_THROW(HistogramZoomOptions::ForImageWidth(0), std::invalid_argument);
}

struct BadOption {
  std::string name;  // the field Check() must name
  std::function<void(HistogramZoomOptions&)> spoil;
};

class HistogramZoomOptionsCheck : public ::testing::TestWithParam<BadOption> {};

TEST_P(HistogramZoomOptionsCheck, NamesTheBadField) {
  HistogramZoomOptions o;
  GetParam().spoil(o);
  EXPECT_THAT(o.Check(), HasSubstr("HistogramZoomOptions." + GetParam().name));
  EXPECT_THAT([&] { HistogramZoom(FeatureSet{}, kQqvga, o); },
              ThrowsMessage<std::invalid_argument>(HasSubstr(GetParam().name)));
}

INSTANTIATE_TEST_SUITE_P(
    Fields, HistogramZoomOptionsCheck,
    ::testing::Values(
        BadOption{"bin_px", [](HistogramZoomOptions& o) { o.bin_px = 1; }},
        BadOption{"bin_threshold_per_px",
                  [](HistogramZoomOptions& o) { o.bin_threshold_per_px = -1; }},
        BadOption{"bin_threshold_per_px",
                  [](HistogramZoomOptions& o) { o.bin_threshold_per_px = std::nan(""); }},
        BadOption{"edge_band_px", [](HistogramZoomOptions& o) { o.edge_band_px = 0; }},
        BadOption{"edge_band_px", [](HistogramZoomOptions& o) { o.edge_band_px = 17; }},
        BadOption{"min_edge_density", [](HistogramZoomOptions& o) { o.min_edge_density = -0.1; }},
        BadOption{"min_each_edge_density",
                  [](HistogramZoomOptions& o) { o.min_each_edge_density = INFINITY; }},
        BadOption{"min_window_px", [](HistogramZoomOptions& o) { o.min_window_px = 0; }},
        BadOption{"min_window_px", [](HistogramZoomOptions& o) { o.min_window_px = 17; }},
        BadOption{"shrink_step_px", [](HistogramZoomOptions& o) { o.shrink_step_px = 0; }},
        BadOption{"shrink", [](HistogramZoomOptions& o) { o.shrink = static_cast<ShrinkRule>(9); }},
        BadOption{"merge",
                  [](HistogramZoomOptions& o) { o.merge = static_cast<OverlapMerge>(9); }}),
    [](const ::testing::TestParamInfo<BadOption>& info) {
      return info.param.name + "_" + std::to_string(info.index);
    });

TEST(HistogramZoom, RejectsAnEmptySizeAndPointsOutsideTheImage) {
  EXPECT_THAT([] { HistogramZoom(FeatureSet{}, cv::Size(0, 120), HistogramZoomOptions{}); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("empty image size 0x120")));
  FeatureSet set;
  set.points = {{3, 4}, {160, 5}};
  EXPECT_THAT([&] { HistogramZoom(set, kQqvga, HistogramZoomOptions{}); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("(160, 5) is outside the 160x120")));
  EXPECT_THAT([&] { HistogramZoomReference(set, kQqvga, HistogramZoomOptions{}); },
              ThrowsMessage<std::invalid_argument>(HasSubstr("outside")));
}

// ---- Edge density arithmetic -------------------------------------------

TEST(ComputeEdgeDensities, HandMadeWindow) {
  // Window x 10..17, y 20..25 (8 x 6), bands 2 px: top rows 20-21, bottom
  // rows 24-25, left columns 10-11, right columns 16-17.
  const std::vector<cv::Point> points{
      {10, 20},  // top-left corner: top and left
      {13, 20},  // top
      {17, 25},  // bottom-right corner: bottom and right
      {11, 23},  // left
      {14, 22},  // interior: no band
      {16, 24},  // bottom and right
      {30, 30},  // outside the window
  };
  const cv::Rect window(10, 20, 8, 6);
  FeatureIntegral integral;
  integral.Build(points, cv::Size(40, 40));
  const EdgeDensities e = ComputeEdgeDensities(integral, window, 2);
  EXPECT_THAT(e.near_edge, ElementsAre(2, 2, 2, 2));
  EXPECT_THAT(e.length_px, ElementsAre(8, 8, 6, 6));
  EXPECT_DOUBLE_EQ(e.density[kEdgeTop], 2.0 / 8);
  EXPECT_DOUBLE_EQ(e.density[kEdgeBottom], 2.0 / 8);
  EXPECT_DOUBLE_EQ(e.density[kEdgeLeft], 2.0 / 6);
  EXPECT_DOUBLE_EQ(e.density[kEdgeRight], 2.0 / 6);
  EXPECT_EQ(e.perimeter_px, 28);
  EXPECT_DOUBLE_EQ(e.collective, 8.0 / 28);  // corners count for both edges
  EXPECT_EQ(e.weakest, kEdgeTop);            // ties: the first
  // Band wider than the window: clipped to it, so every feature counts.
  const EdgeDensities wide = ComputeEdgeDensities(integral, cv::Rect(10, 20, 3, 2), 5);
  EXPECT_THAT(wide.near_edge, ElementsAre(1, 1, 1, 1));              // only (10, 20) inside
  EXPECT_THAT(e.detached, ElementsAre(false, false, false, false));  // strips hold features
  // The reference counter agrees.
  const ReferenceFeatureCounter reference(points, cv::Size(40, 40));
  EXPECT_EQ(ComputeEdgeDensities(reference, window, 2).near_edge, e.near_edge);
}

TEST(ComputeEdgeDensities, AnEdgeCutOffByAnEmptyStripIsDetached) {
  // A 10x10 window: a full line on row 0, a stray pair on row 9, nothing
  // between. Bands 2 px: the strips just inside them (rows 2-3 and 6-7)
  // are empty, so both are detached; the side strips hold the line.
  std::vector<cv::Point> points;
  for (int x = 0; x < 10; ++x) points.emplace_back(x, 0);
  points.emplace_back(3, 9);
  points.emplace_back(4, 9);
  FeatureIntegral integral;
  integral.Build(points, cv::Size(10, 10));
  const EdgeDensities e = ComputeEdgeDensities(integral, cv::Rect(0, 0, 10, 10), 2);
  EXPECT_THAT(e.detached, ElementsAre(true, true, false, false));
  EXPECT_THAT(e.near_edge, ElementsAre(10, 2, 2, 2));
  // Only windows more than two bands deep can have a detached edge.
  EXPECT_THAT(ComputeEdgeDensities(integral, cv::Rect(0, 0, 10, 4), 2).detached,
              ElementsAre(false, false, false, false));
}

// A stray pair of noise points 7 px below a target, inside a selected bin:
// the pair makes the per-edge floor (2 per 8 px) but is detached.
TEST(HistogramZoom, AStrayPairBelowATargetDoesNotStretchItsWindow) {
  const cv::Rect target(100, 60, 10, 14);
  SyntheticFeatures s(kQqvga);
  s.Outline(target);
  s.Point(100, 80);
  s.Point(101, 80);
  s.Point(103, 78);
  const FeatureSet set = s.ToFeatureSet();
  HistogramZoomOptions o;
  EXPECT_THAT(Rects(HistogramZoom(set, kQqvga, o).windows), ElementsAre(target));
  o.detached_edges_fail = false;
  o.min_each_edge_density = 0;  // the thesis: the collective test alone
  const std::vector<cv::Rect> thesis = Rects(HistogramZoom(set, kQqvga, o).windows);
  ASSERT_THAT(thesis, SizeIs(1));
  EXPECT_GE(thesis[0].height, target.height + 4) << "stretched to the strays";
}

// ---- Zooming on synthetic scenes ----------------------------------------

const cv::Rect kTargetA(20, 30, 12, 10), kTargetB(100, 60, 10, 14);

FeatureSet TwoTargets(uint32_t seed, double noise_density) {
  std::mt19937 rng(seed);
  SyntheticFeatures s(kQqvga);
  s.Target(kTargetA, 0.25, rng);
  s.Target(kTargetB, 0.25, rng);
  s.Noise(noise_density, rng);
  return s.ToFeatureSet();
}

TEST(HistogramZoom, TwoTargetsOnAnEmptyBackgroundGiveTwoTightWindows) {
  const HistogramZoomResult result =
      HistogramZoom(TwoTargets(1, 0.0), kQqvga, HistogramZoomOptions{});
  EXPECT_THAT(Rects(result.windows), ElementsAre(kTargetA, kTargetB));  // exact without noise
  EXPECT_EQ(result.windows[0].feature_count,
            CountFeaturesReference(TwoTargets(1, 0.0).points, kTargetA));
  EXPECT_GT(result.windows[0].edge_density, 0.5);
}

// The test: outline + texture of two rectangles plus sparse noise
// (0.5% of pixels, ~96 points), over many seeds.
TEST(HistogramZoom, TwoTargetsWithSparseNoiseGiveTwoWindowsWithinTwoPixels) {
  for (uint32_t seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const HistogramZoomResult result =
        HistogramZoom(TwoTargets(seed, 0.005), kQqvga, HistogramZoomOptions{});
    ASSERT_THAT(result.windows, SizeIs(2));
    EXPECT_THAT(result.windows[0].rect, RectNear(kTargetA, 2));
    EXPECT_THAT(result.windows[1].rect, RectNear(kTargetB, 2));
  }
}

TEST(HistogramZoom, ATargetSplitByABinBorderIsStillOneWindow) {
  // Columns 26..37 straddle the border at x = 32 of the thesis grid.
  const cv::Rect target(26, 34, 12, 10);
  std::mt19937 rng(3);
  SyntheticFeatures s(kQqvga);
  s.Target(target, 0.25, rng);
  HistogramZoomOptions o;
  o.offset_grid = false;  // the thesis's grid alone
  const HistogramZoomResult result = HistogramZoom(s.ToFeatureSet(), kQqvga, o);
  EXPECT_EQ(result.stats.bins_over_threshold, 2);                        // both halves selected ...
  EXPECT_THAT(Rects(result.windows), ElementsAre(RectNear(target, 1)));  // ... one window
}

TEST(HistogramZoom, ATargetOnABinCornerNeedsTheOffsetGrid) {
  // A 6x6 outline centred on the corner (32, 32) of four bins: 5 features in
  // each, under the threshold (8) in all four; 20 in the offset grid's bin.
  const cv::Rect target(29, 29, 6, 6);
  SyntheticFeatures s(kQqvga);
  s.Outline(target);
  const FeatureSet set = s.ToFeatureSet();
  HistogramZoomOptions o;
  o.offset_grid = false;
  EXPECT_THAT(HistogramZoom(set, kQqvga, o).windows, IsEmpty());
  o.offset_grid = true;
  EXPECT_THAT(Rects(HistogramZoom(set, kQqvga, o).windows), ElementsAre(target));
}

TEST(HistogramZoom, ALoneDenseClusterBelowTheMinimumSizeIsRejected) {
  SyntheticFeatures narrow(kQqvga);
  narrow.Fill(cv::Rect(50, 50, 3, 6));  // 18 features: over the threshold (8), 3 px wide
  const HistogramZoomResult rejected =
      HistogramZoom(narrow.ToFeatureSet(), kQqvga, HistogramZoomOptions{});
  EXPECT_THAT(rejected.windows, IsEmpty());
  EXPECT_GE(rejected.stats.bins_over_threshold, 1);
  EXPECT_EQ(rejected.stats.rejected_too_small, rejected.stats.bins_over_threshold);
  EXPECT_EQ(rejected.stats.accepted, 0);
  // Control: one column wider is at the minimum size and kept.
  SyntheticFeatures wide(kQqvga);
  wide.Fill(cv::Rect(50, 50, 4, 6));
  EXPECT_THAT(Rects(HistogramZoom(wide.ToFeatureSet(), kQqvga, HistogramZoomOptions{}).windows),
              ElementsAre(cv::Rect(50, 50, 4, 6)));
}

TEST(HistogramZoom, EmptyOrSparseInputGivesNoWindows) {
  const HistogramZoomResult empty = HistogramZoom(FeatureSet{}, kQqvga, HistogramZoomOptions{});
  EXPECT_THAT(empty.windows, IsEmpty());
  EXPECT_EQ(empty.stats.features, 0);
  EXPECT_EQ(empty.stats.grid_bins, cv::Size(10, 8));  // 120 / 16 = 7.5 rows
  EXPECT_EQ(empty.stats.bins, 10 * 8 + 10 * 7);       // + the offset grid
  EXPECT_EQ(empty.stats.bin_threshold, 8);
  EXPECT_EQ(empty.stats.bins_over_threshold, 0);
  std::mt19937 rng(5);
  SyntheticFeatures noise(kQqvga);
  noise.Noise(0.005, rng);  // ~1.3 per bin
  EXPECT_THAT(HistogramZoom(noise.ToFeatureSet(), kQqvga, HistogramZoomOptions{}).windows,
              IsEmpty());
}

// A target larger than a bin is covered by several zoom windows (blocking,
// Figure 4.5); the merge modes treat them as 3.5 and 4.5.1 say.
TEST(HistogramZoom, OverlappingWindowsAreUnionedOrReducedToTheLargest) {
  const cv::Rect big(40, 40, 40, 30);
  std::mt19937 rng(11);
  SyntheticFeatures s(kQqvga);
  s.Target(big, 0.3, rng);
  const FeatureSet set = s.ToFeatureSet();
  HistogramZoomOptions o;
  o.merge = OverlapMerge::kNone;
  const HistogramZoomResult none = HistogramZoom(set, kQqvga, o);
  ASSERT_GE(none.windows.size(), 3u);
  int overlapping_pairs = 0;
  for (size_t i = 0; i < none.windows.size(); ++i)
    for (size_t j = i + 1; j < none.windows.size(); ++j)
      overlapping_pairs += RectsOverlap(none.windows[i].rect, none.windows[j].rect);
  ASSERT_GT(overlapping_pairs, 0);

  o.merge = OverlapMerge::kUnion;
  const HistogramZoomResult unioned = HistogramZoom(set, kQqvga, o);
  EXPECT_GT(unioned.stats.merge.unions_made, 0);
  EXPECT_THAT(Rects(unioned.windows), ElementsAre(RectNear(big, 2)));
  EXPECT_EQ(unioned.windows[0].merged,
            static_cast<int>(none.windows.size()) + none.stats.merge.duplicates_removed);
  EXPECT_EQ(unioned.windows[0].feature_count,
            CountFeaturesReference(set.points, unioned.windows[0].rect));

  o.merge = OverlapMerge::kKeepLargest;
  const HistogramZoomResult largest = HistogramZoom(set, kQqvga, o);
  EXPECT_GT(largest.stats.merge.dropped_overlapping, 0);
  int largest_area = 0;
  for (const ZoomWindow& w : none.windows) largest_area = std::max(largest_area, w.rect.area());
  ASSERT_FALSE(largest.windows.empty());
  int kept_largest = 0;
  for (const ZoomWindow& w : largest.windows) kept_largest = std::max(kept_largest, w.rect.area());
  EXPECT_EQ(kept_largest, largest_area);
  for (size_t i = 0; i < largest.windows.size(); ++i)
    for (size_t j = i + 1; j < largest.windows.size(); ++j)
      EXPECT_FALSE(RectsOverlap(largest.windows[i].rect, largest.windows[j].rect));
}

void ExpectSameResult(const HistogramZoomResult& fast, const HistogramZoomResult& reference) {
  ASSERT_EQ(fast.windows.size(), reference.windows.size());
  for (size_t i = 0; i < fast.windows.size(); ++i) {
    const ZoomWindow& a = fast.windows[i];
    const ZoomWindow& b = reference.windows[i];
    EXPECT_EQ(a.rect, b.rect) << "window " << i;
    EXPECT_EQ(a.feature_count, b.feature_count) << "window " << i;
    EXPECT_EQ(a.edge_density, b.edge_density) << "window " << i;  // bit-for-bit
    EXPECT_EQ(a.grid, b.grid) << "window " << i;
    EXPECT_EQ(a.bin, b.bin) << "window " << i;
    EXPECT_EQ(a.merged, b.merged) << "window " << i;
  }
  EXPECT_EQ(fast.stats.bins_over_threshold, reference.stats.bins_over_threshold);
  EXPECT_EQ(fast.stats.accepted, reference.stats.accepted);
  EXPECT_EQ(fast.stats.rejected_too_small, reference.stats.rejected_too_small);
  EXPECT_EQ(fast.stats.rejected_empty, reference.stats.rejected_empty);
  EXPECT_EQ(fast.stats.iterations, reference.stats.iterations);
  EXPECT_EQ(fast.stats.merge.unions_made, reference.stats.merge.unions_made);
  EXPECT_EQ(fast.stats.merge.dropped_overlapping, reference.stats.merge.dropped_overlapping);
  ASSERT_EQ(fast.trace.size(), reference.trace.size());
  for (size_t i = 0; i < fast.trace.size(); ++i) {
    EXPECT_EQ(fast.trace[i].windows, reference.trace[i].windows) << "trace " << i;
    EXPECT_EQ(fast.trace[i].outcome, reference.trace[i].outcome) << "trace " << i;
  }
}

TEST(HistogramZoom, FastCountingGivesTheReferenceResultOnRandomScenes) {
  int windows_seen = 0;
  // Awkward sizes too: smaller than a bin (the offset grid has no bins),
  // one partial bin, odd sizes.
  for (const cv::Size size :
       {kQqvga, cv::Size(97, 61), cv::Size(320, 240), cv::Size(7, 5), cv::Size(20, 9)}) {
    for (uint32_t seed = 1; seed <= 12; ++seed) {
      const FeatureSet set = testing::MakeRandomScene(size, seed * 31 + size.width).features;
      HistogramZoomOptions o = HistogramZoomOptions::ForImageWidth(std::max(size.width, 160));
      o.keep_trace = true;
      o.shrink = seed % 2 ? ShrinkRule::kWeakestEdge : ShrinkRule::kAllWeakEdges;
      o.merge = static_cast<OverlapMerge>(seed % 3);
      o.offset_grid = seed % 4 != 0;
      SCOPED_TRACE("size " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                   " seed " + std::to_string(seed));
      const HistogramZoomResult fast = HistogramZoom(set, size, o);
      ExpectSameResult(fast, HistogramZoomReference(set, size, o));
      windows_seen += static_cast<int>(fast.windows.size());
    }
  }
  EXPECT_GT(windows_seen, 30);  // not vacuous
}

TEST(HistogramZoom, TraceIsTheSuccessionOfShrinkingWindowsPerSelectedBin) {
  HistogramZoomOptions o;
  o.keep_trace = true;
  const FeatureSet set = TwoTargets(2, 0.005);
  const HistogramZoomResult result = HistogramZoom(set, kQqvga, o);
  ASSERT_EQ(static_cast<int>(result.trace.size()), result.stats.bins_over_threshold);
  int accepted = 0;
  for (const ZoomTrace& t : result.trace) {
    ASSERT_FALSE(t.windows.empty());
    const cv::Rect& start = t.windows.front();
    EXPECT_LE(start.width, o.bin_px);
    EXPECT_LE(start.height, o.bin_px);
    EXPECT_TRUE(start.contains(cv::Point(static_cast<int>(std::lround(t.mean_centre.x)),
                                         static_cast<int>(std::lround(t.mean_centre.y)))));
    EXPECT_GT(t.bin_features, result.stats.bin_threshold);
    for (size_t k = 1; k < t.windows.size(); ++k)
      EXPECT_EQ(t.windows[k] & t.windows[k - 1], t.windows[k]) << "step " << k << " grew";
    if (t.outcome == ZoomOutcome::kAccepted) {
      ++accepted;
      EXPECT_GE(t.windows.back().width, o.min_window_px);
    }
  }
  EXPECT_EQ(accepted, result.stats.accepted);
  o.keep_trace = false;
  EXPECT_THAT(HistogramZoom(set, kQqvga, o).trace, IsEmpty());
}

TEST(HistogramZoom, WorkspaceIsReusedWithoutReallocation) {
  HistogramZoomWorkspace ws;
  HistogramZoomResult result;
  const HistogramZoomOptions o;
  const FeatureSet first = TwoTargets(4, 0.005);
  HistogramZoom(first, kQqvga, o, ws, result);
  const std::vector<cv::Rect> first_rects = Rects(result.windows);
  ASSERT_FALSE(first_rects.empty());
  struct Buffers {
    const void* mask;
    const void* table;
    const void* bins;
    const void* sum_x;
    const void* sum_y;
    const void* bin_of_x;
    const void* candidates;
    size_t candidates_capacity;
    const void* windows;
    size_t windows_capacity;
    bool operator==(const Buffers&) const = default;
  };
  const auto buffers = [&] {
    return Buffers{ws.integral.mask().data,  ws.integral.table().data, ws.bin_count.data(),
                   ws.bin_sum_x.data(),      ws.bin_sum_y.data(),      ws.bin_of_x.data(),
                   ws.candidates.data(),     ws.candidates.capacity(), result.windows.data(),
                   result.windows.capacity()};
  };
  const Buffers before = buffers();
  HistogramZoom(first, kQqvga, o, ws, result);  // the same frame again
  EXPECT_TRUE(buffers() == before);
  EXPECT_EQ(Rects(result.windows), first_rects);
  HistogramZoom(TwoTargets(5, 0.002), kQqvga, o, ws, result);  // another frame
  EXPECT_TRUE(buffers() == before);
  EXPECT_THAT(result.windows, SizeIs(2));
}

// ForImageWidth keeps the zoom's geometry: the scene drawn 8x larger (1-px
// outlines, texture thinned so that a band holds as many features per pixel
// of edge) gives the 8x windows.
TEST(HistogramZoom, ForImageWidthGivesTheSameWindowsAtEightTimesTheResolution) {
  const cv::Size hd(1280, 960);
  std::mt19937 rng(8);
  SyntheticFeatures s(hd);
  const auto scaled = [](const cv::Rect& r) {
    return cv::Rect(r.x * 8, r.y * 8, r.width * 8, r.height * 8);
  };
  s.Target(scaled(kTargetA), 0.25 / 8, rng);
  s.Target(scaled(kTargetB), 0.25 / 8, rng);
  s.Noise(0.005 / 64, rng);
  const HistogramZoomResult result =
      HistogramZoom(s.ToFeatureSet(), hd, HistogramZoomOptions::ForImageWidth(1280));
  EXPECT_THAT(Rects(result.windows),
              ElementsAre(RectNear(scaled(kTargetA), 2), RectNear(scaled(kTargetB), 2)));
}

}  // namespace
}  // namespace raven

namespace raven {
namespace {

// The scene generator is a library of its own: its truth must hold.
TEST(SyntheticScene, TargetBoxesAreTightAndTargetsApart) {
  int targets = 0;
  for (uint32_t seed = 1; seed <= 30; ++seed) {
    const testing::SyntheticScene scene = testing::MakeRandomScene(kQqvga, seed);
    const FeatureIntegral integral = [&] {
      FeatureIntegral i;
      i.Build(scene.features.points, kQqvga);
      return i;
    }();
    for (size_t a = 0; a < scene.targets.size(); ++a) {
      const cv::Rect& t = scene.targets[a];
      EXPECT_EQ(integral.BoundingBox(t), t) << "seed " << seed << ": box not tight";
      for (size_t b = a + 1; b < scene.targets.size(); ++b)
        EXPECT_GE(RectGapPx(t, scene.targets[b]), 6) << "seed " << seed;
      ++targets;
    }
  }
  EXPECT_GT(targets, 60);
}

// The measurement behind the defaults (see HistogramZoomOptions): on random
// scenes of rectangles, discs and triangles with texture, clutter patches
// and noise, the defaults find more targets, and tighter, than the literal
// thesis method (collective test only, all weak edges at once, one grid).
// Also a regression guard: each "beyond the thesis" default must keep
// paying for itself.
TEST(HistogramZoomAccuracy, DefaultsBeatTheLiteralThesisOnRandomScenes) {
  HistogramZoomOptions thesis;
  thesis.shrink = ShrinkRule::kAllWeakEdges;
  thesis.min_each_edge_density = 0;
  thesis.offset_grid = false;
  thesis.detached_edges_fail = false;
  const HistogramZoomOptions defaults;
  testing::ZoomScore thesis_score, default_score;
  HistogramZoomWorkspace ws;
  HistogramZoomResult result;
  for (uint32_t seed = 1; seed <= 150; ++seed) {
    const testing::SyntheticScene scene = testing::MakeRandomScene(kQqvga, seed);
    HistogramZoom(scene.features, kQqvga, thesis, ws, result);
    testing::Score(result.windows, scene, 2, thesis_score);
    HistogramZoom(scene.features, kQqvga, defaults, ws, result);
    testing::Score(result.windows, scene, 2, default_score);
  }
  const auto row = [](const char* name, const testing::ZoomScore& s) {
    return std::string(name) + ": detected " + std::to_string(s.detection_rate()) +
           ", within 2 px " + std::to_string(s.tight_rate()) + ", mean IoU " +
           std::to_string(s.mean_iou()) + ", false windows per scene " +
           std::to_string(s.false_per_scene());
  };
  RecordProperty("thesis", row("thesis", thesis_score));
  RecordProperty("defaults", row("defaults", default_score));
  std::printf("%s\n%s\n", row("thesis  ", thesis_score).c_str(),
              row("defaults", default_score).c_str());
  ASSERT_GT(thesis_score.targets, 400);
  EXPECT_GT(default_score.detection_rate(), thesis_score.detection_rate() + 0.03);
  EXPECT_GT(default_score.tight_rate(), thesis_score.tight_rate() + 0.15);
  EXPECT_LE(default_score.false_per_scene(), thesis_score.false_per_scene());
}

}  // namespace
}  // namespace raven
