// The left-right consistency check (match/left_right_check.h) on a
// synthetic scene: a textured box at one disparity in front of a textured
// background at a smaller one, and a flat grey stripe with no texture.
#include "raven/match/left_right_check.h"

#include <gtest/gtest.h>

#include "box_scene.h"

namespace raven {
namespace {

constexpr int kWidth = 160, kHeight = 120;
const cv::Rect kBox(60, 40, 24, 30);  // right-image pixels
constexpr double kBoxDisparity = 9.0, kBackgroundDisparity = 3.0;
const cv::Rect kGrey(120, 0, 40, kHeight);

using Scene = testing::BoxScene;

Scene MakeScene() {
  return testing::MakeBoxScene(kBox, kBoxDisparity, kBackgroundDisparity, kGrey, cv::Scalar(90, 140, 120), 5, kWidth, kHeight);
}

bool Consistent(const Scene& s, const cv::Rect& window, double disparity, const LeftRightCheckOptions& o = {}) {
  CorrespondenceWorkspace ws;  // unit colour gains
  return IsLeftRightConsistent(s.left, s.right, window, disparity, o, CorrespondenceOptions{}, ws);
}

TEST(LeftRightCheck, TheBackMatchOfAGoodMatchIsItsDisparity) {
  const Scene s = MakeScene();
  CorrespondenceWorkspace ws;
  const WindowCorrespondence box = CorrespondBack(s.left, s.right, cv::Rect(64, 44, 14, 12), kBoxDisparity, 3,
                                                  CorrespondenceOptions{}, ws);
  ASSERT_TRUE(box.accepted());
  EXPECT_NEAR(box.disparity_px, kBoxDisparity, 0.1);
  const WindowCorrespondence back = CorrespondBack(s.left, s.right, cv::Rect(10, 80, 16, 10), 3.4, 3,
                                                   CorrespondenceOptions{}, ws);
  ASSERT_TRUE(back.accepted());
  EXPECT_NEAR(back.disparity_px, kBackgroundDisparity, 0.1) << "the surface's disparity, not the rounded column's";
  EXPECT_TRUE(Consistent(s, cv::Rect(64, 44, 14, 12), kBoxDisparity));
  EXPECT_TRUE(Consistent(s, cv::Rect(10, 80, 16, 10), kBackgroundDisparity));
}

// Matched at too large a disparity (what a window on the background beside
// an object's right side gets, its own colours hidden from the left camera
// there), the left window shows something farther: inconsistent.
TEST(LeftRightCheck, AMatchTooNearIsInconsistent) {
  const Scene s = MakeScene();
  EXPECT_FALSE(Consistent(s, cv::Rect(10, 80, 16, 10), kBackgroundDisparity + 3.0));
  LeftRightCheckOptions loose;
  loose.tolerance_px = 3.5;
  EXPECT_TRUE(Consistent(s, cv::Rect(10, 80, 16, 10), kBackgroundDisparity + 3.0, loose));
  LeftRightCheckOptions off;
  off.enabled = false;
  EXPECT_TRUE(Consistent(s, cv::Rect(10, 80, 16, 10), kBackgroundDisparity + 3.0, off));
}

// The other way round (the left window shows something nearer) is not what
// occlusion does: the window is kept. So is a back-match with no texture to
// go on, and a left window outside the image.
TEST(LeftRightCheck, OtherwiseTheWindowIsKept) {
  const Scene s = MakeScene();
  EXPECT_TRUE(Consistent(s, cv::Rect(64, 44, 14, 12), kBoxDisparity - 3.0));
  EXPECT_TRUE(Consistent(s, cv::Rect(kGrey.x + 5, 20, 16, 10), 8.0));
  EXPECT_TRUE(Consistent(s, cv::Rect(kWidth - 10, 20, 8, 10), 6.0));
  CorrespondenceWorkspace ws;
  EXPECT_EQ(CorrespondBack(s.left, s.right, cv::Rect(kWidth - 10, 20, 8, 10), 6.0, 3, CorrespondenceOptions{}, ws)
                .status,
            CorrespondenceStatus::kNoRoom);
}

TEST(LeftRightCheck, RefusesBadOptions) {
  const Scene s = MakeScene();
  LeftRightCheckOptions bad;
  bad.tolerance_px = 0;
  EXPECT_NE(bad.Check().find("tolerance_px"), std::string::npos);
  EXPECT_THROW(Consistent(s, cv::Rect(64, 44, 14, 12), kBoxDisparity, bad), std::invalid_argument);
  bad = {};
  bad.search_px = 0;
  EXPECT_NE(bad.Check().find("search_px"), std::string::npos);
  EXPECT_TRUE(LeftRightCheckOptions{}.Check().empty());
}

}  // namespace
}  // namespace raven
