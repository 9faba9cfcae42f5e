// The depth-edge test (match/depth_edge.h) on a synthetic scene: a textured
// box at one disparity in front of a textured background at a smaller one,
// and a flat grey stripe with no texture.
#include "raven/match/depth_edge.h"

#include <gtest/gtest.h>

#include "box_scene.h"

namespace raven {
namespace {

constexpr int kWidth = 160, kHeight = 120;
const cv::Rect kBox(60, 40, 24, 30);  // right-image pixels
constexpr double kBoxDisparity = 9.0, kBackgroundDisparity = 3.0;
const cv::Rect kGrey(110, 0, 50, kHeight);  // no texture: nothing to match

using Scene = testing::BoxScene;

Scene MakeScene() {
  return testing::MakeBoxScene(kBox, kBoxDisparity, kBackgroundDisparity, kGrey, cv::Scalar(128, 128, 128), 11, kWidth, kHeight);
}

DepthEdgeSplit Split(const Scene& s, const cv::Rect& window, double disparity, const DepthEdgeOptions& options = {}) {
  CorrespondenceWorkspace ws;  // unit colour gains
  return SplitAtDepthEdge(s.left, s.right, window, disparity, options, CorrespondenceOptions{}, ws);
}

TEST(DepthEdge, AWindowOnOneSurfaceIsKept) {
  const Scene s = MakeScene();
  EXPECT_FALSE(Split(s, cv::Rect(64, 44, 16, 12), kBoxDisparity).straddles);
  EXPECT_FALSE(Split(s, cv::Rect(10, 80, 20, 12), kBackgroundDisparity).straddles);
}

TEST(DepthEdge, AWindowAcrossTheBoxsSideIsItsMatchedHalf) {
  const Scene s = MakeScene();
  // Across the box's left side, where the background is seen by both
  // cameras (beside its right side the box hides it from the left one): 7
  // columns of background, then 7 of the box; matched as a whole at the
  // box's disparity, the window is the box's half.
  const cv::Rect across(kBox.x - 7, 50, 14, 10);
  const DepthEdgeSplit split = Split(s, across, kBoxDisparity);
  ASSERT_TRUE(split.straddles);
  EXPECT_EQ(split.half, cv::Rect(across.x + 7, across.y, 7, across.height));
  EXPECT_NEAR(split.disparity_px, kBoxDisparity, 0.25);
  // Matched nearer the background's disparity instead, the background's half.
  const DepthEdgeSplit other = Split(s, across, kBackgroundDisparity + 0.5);
  ASSERT_TRUE(other.straddles);
  EXPECT_EQ(other.half, cv::Rect(across.x, across.y, 7, across.height));
  EXPECT_NEAR(other.disparity_px, kBackgroundDisparity, 0.25);
  // An odd width: the halves are the outer floor(w / 2) columns each.
  const cv::Rect odd(kBox.x - 6, 60, 13, 8);
  const DepthEdgeSplit o = Split(s, odd, kBoxDisparity);
  ASSERT_TRUE(o.straddles);
  EXPECT_EQ(o.half, cv::Rect(odd.x + 7, odd.y, 6, odd.height));
}

// When neither half has the window's disparity, both are mixtures (the
// window's match is no half's): the window is kept.
TEST(DepthEdge, AWindowWhoseHalvesAreBothMixturesIsKept) {
  const Scene s = MakeScene();
  const cv::Rect across(kBox.x - 7, 50, 14, 10);
  // Matched half way between the two surfaces' disparities: the halves
  // disagree, but neither is at the window's disparity.
  EXPECT_FALSE(Split(s, across, 0.5 * (kBoxDisparity + kBackgroundDisparity)).straddles);
}

TEST(DepthEdge, AHalfWithNoTextureSaysNothing) {
  const Scene s = MakeScene();
  // Half on the background texture, half on the flat grey stripe.
  EXPECT_FALSE(Split(s, cv::Rect(kGrey.x - 8, 20, 16, 10), kBackgroundDisparity).straddles);
}

TEST(DepthEdge, NarrowWindowsAndTheTestOffAreNotTested) {
  const Scene s = MakeScene();
  const cv::Rect across(kBox.x - 7, 50, 14, 10);
  EXPECT_TRUE(Split(s, across, kBoxDisparity).straddles);
  DepthEdgeOptions narrow_limit;
  narrow_limit.min_width_px = 15;
  EXPECT_FALSE(Split(s, across, kBoxDisparity, narrow_limit).straddles);
  DepthEdgeOptions off;
  off.min_width_px = 0;
  EXPECT_FALSE(Split(s, across, kBoxDisparity, off).straddles);
  // A step within the tolerance is one surface.
  DepthEdgeOptions tolerant;
  tolerant.tolerance_px = 7.0;
  EXPECT_FALSE(Split(s, across, kBoxDisparity, tolerant).straddles);
}

bool Interior(const Scene& s, const cv::Rect& window, double disparity, const DepthEdgeOptions& options = {}) {
  CorrespondenceWorkspace ws;
  return InteriorAgrees(s.left, s.right, window, disparity, options, CorrespondenceOptions{}, ws);
}

TEST(InteriorTest, AWindowMatchedByItsBordersIsRefused) {
  const Scene s = MakeScene();
  // Six columns of background either side of the box: the interior (a
  // quarter of the width cut each side) lies on the box.
  const cv::Rect around(kBox.x - 6, 50, kBox.width + 12, 10);
  // Found at the background's disparity (its borders'), the interior says
  // the box's: the window's match came from its borders.
  EXPECT_FALSE(Interior(s, around, kBackgroundDisparity));
  // Found at the box's disparity, the interior agrees.
  EXPECT_TRUE(Interior(s, around, kBoxDisparity));
  // A window on one surface agrees with its interior.
  EXPECT_TRUE(Interior(s, cv::Rect(64, 44, 16, 12), kBoxDisparity));
  EXPECT_TRUE(Interior(s, cv::Rect(10, 80, 20, 12), kBackgroundDisparity));
}

TEST(InteriorTest, ATexturelessInteriorNarrowWindowsAndTheTestOffSayNothing) {
  const Scene s = MakeScene();
  // Background columns either side of a stretch of the flat stripe: the
  // interior has nothing to match.
  EXPECT_TRUE(Interior(s, cv::Rect(kGrey.x - 6, 20, 24, 10), kBackgroundDisparity));
  const cv::Rect around(kBox.x - 6, 50, kBox.width + 12, 10);
  DepthEdgeOptions narrow_limit;
  narrow_limit.min_width_px = around.width + 1;
  EXPECT_TRUE(Interior(s, around, kBackgroundDisparity, narrow_limit));
  DepthEdgeOptions off;
  off.interior_test = false;
  EXPECT_TRUE(Interior(s, around, kBackgroundDisparity, off));
  // A cut that leaves the box's edges in the interior still sees the box.
  DepthEdgeOptions thin;
  thin.interior_cut = 0.1;
  EXPECT_FALSE(Interior(s, around, kBackgroundDisparity, thin));
  DepthEdgeOptions bad;
  bad.interior_cut = 0.5;
  EXPECT_NE(bad.Check().find("interior_cut"), std::string::npos);
  EXPECT_THROW(Interior(s, around, kBoxDisparity, bad), std::invalid_argument);
}

TEST(DepthEdge, RefusesBadOptions) {
  const Scene s = MakeScene();
  DepthEdgeOptions bad;
  bad.search_px = 0;
  EXPECT_NE(bad.Check().find("search_px"), std::string::npos);
  EXPECT_THROW(Split(s, cv::Rect(64, 44, 16, 12), kBoxDisparity, bad), std::invalid_argument);
  bad = {};
  bad.tolerance_px = 0;
  EXPECT_NE(bad.Check().find("tolerance_px"), std::string::npos);
  bad = {};
  bad.min_width_px = -1;
  EXPECT_NE(bad.Check().find("min_width_px"), std::string::npos);
  EXPECT_TRUE(DepthEdgeOptions{}.Check().empty());
}

}  // namespace
}  // namespace raven
