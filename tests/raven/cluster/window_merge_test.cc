#include "raven/cluster/window_merge.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <vector>

namespace raven {
namespace {

using ::testing::ElementsAre;
using ::testing::Field;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using ::testing::ThrowsMessage;
using ::testing::UnorderedElementsAre;

ZoomWindow Window(cv::Rect rect, int features = 10) {
  ZoomWindow w;
  w.rect = rect;
  w.feature_count = features;
  return w;
}

std::vector<cv::Rect> Rects(const std::vector<ZoomWindow>& windows) {
  std::vector<cv::Rect> rects;
  for (const ZoomWindow& w : windows) rects.push_back(w.rect);
  return rects;
}

// A chain: A overlaps B, B overlaps C, A and C apart; D elsewhere; E touches
// D (shares an edge, no pixel).
const cv::Rect kA(10, 10, 20, 20), kB(25, 12, 10, 10), kC(33, 14, 6, 6), kD(60, 60, 8, 8),
    kE(68, 60, 8, 8);

TEST(MergeOverlappingWindows, UnionReplacesOverlapsByTheirBoundingRectUntilNoneOverlap) {
  std::vector<ZoomWindow> windows{Window(kC, 5), Window(kD), Window(kA, 30), Window(kE),
                                  Window(kB, 12)};
  MergeStats stats;
  MergeOverlappingWindows(OverlapMerge::kUnion, windows, stats);
  EXPECT_THAT(Rects(windows), ElementsAre(cv::Rect(10, 10, 29, 20), kD, kE));
  EXPECT_EQ(stats.unions_made, 2);
  EXPECT_EQ(stats.dropped_overlapping, 0);
  EXPECT_EQ(windows[0].merged, 3);
  EXPECT_EQ(windows[0].feature_count, 30);  // provenance of the richest member
  for (size_t i = 0; i < windows.size(); ++i)
    for (size_t j = i + 1; j < windows.size(); ++j)
      EXPECT_FALSE(RectsOverlap(windows[i].rect, windows[j].rect));
}

TEST(MergeOverlappingWindows, UnionRepeatsWhenAGrownWindowReachesAnother) {
  // A and B overlap; their union reaches F, which overlaps neither alone.
  const cv::Rect a(0, 0, 10, 10), b(8, 8, 10, 10), f(15, 0, 3, 3);
  ASSERT_FALSE(RectsOverlap(a, f));
  ASSERT_FALSE(RectsOverlap(b, f));
  std::vector<ZoomWindow> windows{Window(f), Window(a), Window(b)};
  MergeStats stats;
  MergeOverlappingWindows(OverlapMerge::kUnion, windows, stats);
  EXPECT_THAT(Rects(windows), ElementsAre(cv::Rect(0, 0, 18, 18)));
  EXPECT_EQ(stats.unions_made, 2);
}

TEST(MergeOverlappingWindows, KeepLargestDropsWindowsOverlappingALargerKeptOne) {
  std::vector<ZoomWindow> windows{Window(kC), Window(kB), Window(kD), Window(kA), Window(kE)};
  MergeStats stats;
  MergeOverlappingWindows(OverlapMerge::kKeepLargest, windows, stats);
  // B overlaps the larger A and goes; C overlapped only B, which was dropped.
  EXPECT_THAT(Rects(windows), ElementsAre(kA, kC, kD, kE));
  EXPECT_EQ(stats.dropped_overlapping, 1);
  EXPECT_EQ(windows[0].merged, 2);
}

TEST(MergeOverlappingWindows, NoneKeepsOverlapsButRemovesExactDuplicates) {
  std::vector<ZoomWindow> windows{Window(kB), Window(kA), Window(kB, 40), Window(kA)};
  MergeStats stats;
  MergeOverlappingWindows(OverlapMerge::kNone, windows, stats);
  EXPECT_THAT(Rects(windows), ElementsAre(kA, kB));
  EXPECT_EQ(stats.duplicates_removed, 2);
  EXPECT_EQ(windows[1].feature_count, 40);
  EXPECT_EQ(windows[1].merged, 2);
}

TEST(MergeOverlappingWindows, EmptyStaysEmptyAndABadModeThrows) {
  std::vector<ZoomWindow> windows;
  MergeStats stats;
  MergeOverlappingWindows(OverlapMerge::kUnion, windows, stats);
  EXPECT_THAT(windows, IsEmpty());
  EXPECT_THROW(MergeOverlappingWindows(static_cast<OverlapMerge>(7), windows, stats),
               std::invalid_argument);
  EXPECT_STREQ(OverlapMergeName(OverlapMerge::kKeepLargest), "keep-largest");
}

TEST(RectGapPx, ZeroWhenTouchingOrOverlappingElseTheLargerAxisGap) {
  EXPECT_EQ(RectGapPx(cv::Rect(0, 0, 10, 10), cv::Rect(10, 0, 5, 5)), 0);   // touching
  EXPECT_EQ(RectGapPx(cv::Rect(0, 0, 10, 10), cv::Rect(5, 5, 10, 10)), 0);  // overlapping
  EXPECT_EQ(RectGapPx(cv::Rect(0, 0, 10, 10), cv::Rect(12, 3, 5, 5)), 2);
  EXPECT_EQ(RectGapPx(cv::Rect(12, 3, 5, 5), cv::Rect(0, 0, 10, 10)), 2);   // symmetric
  EXPECT_EQ(RectGapPx(cv::Rect(0, 0, 10, 10), cv::Rect(11, 14, 5, 5)), 4);  // diagonal: max
}

RangedWindow Ranged(cv::Rect rect, double disparity_px, int index) {
  RangedWindow w;
  w.rect = rect;
  w.disparity_px = disparity_px;
  w.index = index;
  return w;
}

// Figure 4.5: a close SUV broken into blocks at one disparity, next to a pole
// at another.
TEST(FuseWindowsByRange, FusesSameDisparityNeighboursAndKeepsOtherDisparitiesApart) {
  const std::vector<RangedWindow> in{
      Ranged({20, 30, 16, 12}, 12.0, 0),  // SUV, left block
      Ranged({37, 30, 16, 12}, 12.4, 1),  // SUV, right block: 1 px gap
      Ranged({20, 43, 33, 6}, 11.8, 2),   // SUV, lower block: 1 px below
      Ranged({54, 20, 4, 40}, 6.0, 3),    // pole beside the SUV: 1 px gap, far behind
      Ranged({90, 30, 16, 12}, 12.1, 4),  // same range, far away: another object
  };
  std::vector<RangedWindow> out;
  const int fusions = FuseWindowsByRange(in, FuseOptions{}, out);
  EXPECT_EQ(fusions, 2);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_THAT(out, UnorderedElementsAre(Field(&RangedWindow::rect, cv::Rect(20, 30, 33, 19)),
                                        Field(&RangedWindow::rect, cv::Rect(54, 20, 4, 40)),
                                        Field(&RangedWindow::rect, cv::Rect(90, 30, 16, 12))));
  for (const RangedWindow& w : out) {
    if (w.rect.x != 20) {
      EXPECT_EQ(w.members, 1);
      continue;
    }
    EXPECT_EQ(w.members, 3);
    EXPECT_EQ(w.member_area_px, 192 + 192 + 198);
    // Member-area weighted.
    EXPECT_NEAR(w.disparity_px, (192 * 12.0 + 192 * 12.4 + 198 * 11.8) / 582.0, 1e-9);
    // The heavier part at each fusion: blocks 0 and 1 tie (0 stays), then
    // 0+1 (384 px^2) outweighs block 2 (198 px^2).
    EXPECT_EQ(w.index, 0);
  }
}

TEST(FuseWindowsByRange, GapAndToleranceAreLimits) {
  const RangedWindow a = Ranged({0, 0, 10, 10}, 5.0, 0);
  std::vector<RangedWindow> out;
  FuseOptions o;
  o.gap_px = 2;
  o.disparity_tolerance_px = 1.0;
  o.disparity_tolerance_rel = 0.0;
  EXPECT_EQ(FuseWindowsByRange({a, Ranged({12, 0, 10, 10}, 6.0, 1)}, o, out), 1);   // gap 2, diff 1
  EXPECT_EQ(FuseWindowsByRange({a, Ranged({13, 0, 10, 10}, 5.0, 1)}, o, out), 0);   // gap 3
  EXPECT_EQ(FuseWindowsByRange({a, Ranged({12, 0, 10, 10}, 6.01, 1)}, o, out), 0);  // diff 1.01
  o.disparity_tolerance_rel = 0.2;  // 20% of 8 = 1.6 px
  EXPECT_EQ(
      FuseWindowsByRange({Ranged({0, 0, 10, 10}, 6.5, 0), Ranged({5, 5, 10, 10}, 8.0, 1)}, o, out),
      1);
  EXPECT_EQ(
      FuseWindowsByRange({Ranged({0, 0, 10, 10}, 6.3, 0), Ranged({5, 5, 10, 10}, 8.0, 1)}, o, out),
      0);
}

TEST(FuseWindowsByRange, ComparesWithTheFusedDisparitySoChainsDoNotDrift) {
  // Neighbours each 0.9 px apart: pairwise within 1 px, but the far end of
  // the chain is 2.7 px from the start.
  FuseOptions o;
  o.disparity_tolerance_rel = 0.0;
  const std::vector<RangedWindow> in{
      Ranged({0, 0, 10, 10}, 10.0, 0), Ranged({10, 0, 10, 10}, 10.9, 1),
      Ranged({20, 0, 10, 10}, 11.8, 2), Ranged({30, 0, 10, 10}, 12.7, 3)};
  std::vector<RangedWindow> out;
  FuseWindowsByRange(in, o, out);
  EXPECT_GE(out.size(), 2u);  // not one window spanning 2.7 px of disparity
}

TEST(FuseWindowsByRange, EmptyInputOptionsAndBadValues) {
  std::vector<RangedWindow> out{Ranged({0, 0, 1, 1}, 1, 0)};
  EXPECT_EQ(FuseWindowsByRange({}, FuseOptions{}, out), 0);
  EXPECT_THAT(out, IsEmpty());
  EXPECT_EQ(FuseOptions{}.Check(), "");
  FuseOptions bad;
  bad.gap_px = -1;
  EXPECT_THAT(bad.Check(), HasSubstr("gap_px"));
  bad = FuseOptions{};
  bad.disparity_tolerance_px = -0.5;
  EXPECT_THAT(bad.Check(), HasSubstr("disparity_tolerance_px"));
  bad = FuseOptions{};
  bad.disparity_tolerance_rel = 1.5;
  EXPECT_THAT(bad.Check(), HasSubstr("disparity_tolerance_rel"));
  EXPECT_THAT(
      [&] {
        FuseWindowsByRange({Ranged({0, 0, 1, 1}, 1, 0)}, bad, out);
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("disparity_tolerance_rel")));
  EXPECT_THAT(
      [&] {
        FuseWindowsByRange({Ranged({0, 0, 1, 1}, std::nan(""), 7)}, FuseOptions{}, out);
      },
      ThrowsMessage<std::invalid_argument>(HasSubstr("window 0 (index 7)")));
  const FuseOptions hd = FuseOptions::ForImageWidth(1280);
  EXPECT_EQ(hd.gap_px, 16);
  EXPECT_DOUBLE_EQ(hd.disparity_tolerance_px, 8.0);
  EXPECT_DOUBLE_EQ(hd.disparity_tolerance_rel, 0.10);
}

}  // namespace
}  // namespace raven

namespace raven {
namespace {

// The grid finds exactly the windows that comparing each with every kept
// one finds: random windows of 2-40 px (many near-duplicates, some spanning
// several cells), several cell sizes, and a few iou thresholds.
TEST(DropNearDuplicateWindows, KeepsWhatTheAllPairsComparisonKeeps) {
  std::mt19937 rng(11);
  const cv::Size image(160, 120);
  NearDuplicateWorkspace ws;
  std::vector<cv::Rect> kept;
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<cv::Rect> rects;
    const int n = 20 + trial * 5;
    for (int i = 0; i < n; ++i) {
      const int w = std::uniform_int_distribution<int>(2, trial % 3 == 0 ? 40 : 12)(rng);
      const int h = std::uniform_int_distribution<int>(2, 12)(rng);
      const int x = std::uniform_int_distribution<int>(0, image.width - w)(rng);
      const int y = std::uniform_int_distribution<int>(0, image.height - h)(rng);
      rects.emplace_back(x, y, w, h);
      if (i % 3 == 0) {  // a near-duplicate of it
        cv::Rect d(x + 1, y, w, h + 1);
        rects.push_back(d & cv::Rect(0, 0, image.width, image.height));
      }
    }
    std::vector<int> order(rects.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(order.size() - 1 - i);
    const double iou = trial % 2 == 0 ? 0.7 : 0.3;
    std::vector<cv::Rect> expected;
    int expected_dropped = 0;
    for (const int i : order) {
      bool duplicate = false;
      for (const cv::Rect& k : expected) {
        const double inter = (rects[i] & k).area();
        duplicate = duplicate || (inter > 0 && inter >= iou * (rects[i].area() + k.area() - inter));
      }
      if (duplicate) ++expected_dropped; else expected.push_back(rects[i]);
    }
    const int cell = 4 + trial % 5 * 6;
    std::vector<int> kept_index;
    EXPECT_EQ(DropNearDuplicateWindows(rects, order, iou, image, cell, ws, kept, &kept_index),
              expected_dropped)
        << "trial " << trial;
    EXPECT_EQ(kept, expected) << "trial " << trial;
    ASSERT_EQ(kept_index.size(), kept.size()) << "trial " << trial;
    for (size_t k = 0; k < kept.size(); ++k) EXPECT_EQ(rects[kept_index[k]], kept[k]) << "trial " << trial;
  }
}

TEST(DropNearDuplicateWindows, RejectsBadArguments) {
  NearDuplicateWorkspace ws;
  std::vector<cv::Rect> kept;
  const std::vector<cv::Rect> rects = {cv::Rect(0, 0, 4, 4), cv::Rect(10, 10, 4, 4)};
  const std::vector<int> order = {1, 0};
  EXPECT_EQ(DropNearDuplicateWindows(rects, order, 0.5, cv::Size(20, 20), 8, ws, kept), 0);
  EXPECT_THAT(kept, ::testing::ElementsAre(rects[1], rects[0]));
  EXPECT_THROW(DropNearDuplicateWindows(rects, order, 0.0, cv::Size(20, 20), 8, ws, kept),
               std::invalid_argument);
  EXPECT_THROW(DropNearDuplicateWindows(rects, order, 0.5, cv::Size(20, 20), 0, ws, kept),
               std::invalid_argument);
  EXPECT_THROW(DropNearDuplicateWindows(rects, order, 0.5, cv::Size(12, 12), 8, ws, kept),
               std::invalid_argument);  // the second rect leaves the image
  // A rect listed twice is a duplicate of itself the second time.
  const std::vector<int> twice = {0, 1, 0};
  EXPECT_EQ(DropNearDuplicateWindows(rects, twice, 0.5, cv::Size(20, 20), 8, ws, kept), 1);
  EXPECT_THAT(kept, ::testing::ElementsAre(rects[0], rects[1]));
  const std::vector<int> bad_order = {2};
  EXPECT_THROW(DropNearDuplicateWindows(rects, bad_order, 0.5, cv::Size(20, 20), 8, ws, kept),
               std::invalid_argument);
}

}  // namespace
}  // namespace raven
