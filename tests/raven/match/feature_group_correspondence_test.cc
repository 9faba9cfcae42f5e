#include "raven/match/feature_group_correspondence.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace raven {
namespace {

constexpr int kWidth = 160, kHeight = 120;

cv::Mat Texture(int rows, int cols, uint32_t seed, double blur = 1.0) {
  cv::Mat t(rows, cols, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(t, cv::RNG::UNIFORM, 20, 236);
  cv::GaussianBlur(t, t, cv::Size(0, 0), blur);
  return t;
}

// A textured rectangle at a known (subpixel) disparity in front of a
// textured background at another disparity: both images resampled from the
// same sources.
struct Scene {
  cv::Mat left, right;
  cv::Rect window;
};

Scene MakeScene(double disparity, double background_disparity = 0.7) {
  const cv::Mat background = Texture(kHeight, kWidth + 60, 1, 2.0);
  const cv::Mat object = Texture(32, 40, 2);
  Scene s;
  s.window = cv::Rect(60, 44, 40, 32);
  cv::warpAffine(background, s.right, cv::Matx23d(1, 0, -30, 0, 1, 0), cv::Size(kWidth, kHeight),
                 cv::INTER_CUBIC);
  cv::warpAffine(background, s.left, cv::Matx23d(1, 0, background_disparity - 30, 0, 1, 0),
                 cv::Size(kWidth, kHeight), cv::INTER_CUBIC);
  // The object: pasted with a margin so that resampling never reads the background.
  cv::Mat padded;
  cv::copyMakeBorder(object, padded, 4, 4, 4, 4, cv::BORDER_REFLECT);
  cv::Mat right_obj, left_obj;
  cv::warpAffine(padded, right_obj, cv::Matx23d(1, 0, -4, 0, 1, -4), object.size(), cv::INTER_CUBIC);
  right_obj.copyTo(s.right(s.window));
  const double x = s.window.x + disparity;
  const int x0 = static_cast<int>(std::floor(x));
  cv::warpAffine(padded, left_obj, cv::Matx23d(1, 0, x - x0 - 5, 0, 1, -4),
                 cv::Size(object.cols - 1, object.rows), cv::INTER_CUBIC);
  left_obj.copyTo(s.left(cv::Rect(x0 + 1, s.window.y, object.cols - 1, object.rows)));
  return s;
}

TEST(FeatureGroupCorrespondence, TexturedRectangleWithinATenthOfAPixel) {
  CorrespondenceOptions options;
  CorrespondenceWorkspace ws;
  std::vector<WindowCorrespondence> out;
  double worst = 0;
  for (double d = 1.0; d < 20.0; d += 1.37) {
    const Scene s = MakeScene(d);
    // The window strictly inside the object: the object's own band.
    const cv::Rect inner(s.window.x + 2, s.window.y + 2, s.window.width - 6, s.window.height - 4);
    CorrespondWindows(s.left, s.right, std::span<const cv::Rect>(&inner, 1), options, out, ws);
    ASSERT_EQ(out.size(), 1u);
    ASSERT_TRUE(out[0].accepted()) << CorrespondenceStatusName(out[0].status) << " d=" << d;
    worst = std::max(worst, std::abs(out[0].disparity_px - d));
    EXPECT_EQ(out[0].disparity_whole_px, static_cast<int>(std::lround(d))) << d;
  }
  EXPECT_LT(worst, 0.1);
}

TEST(FeatureGroupCorrespondence, ColourBalanceRemovesACameraGainMismatch) {
  Scene s = MakeScene(6.3);
  s.left.convertTo(s.left, -1, 1.15, 0);  // left camera 15 % brighter
  const cv::Rect inner(s.window.x + 2, s.window.y + 2, 30, 26);
  CorrespondenceWorkspace ws;
  CorrespondenceOptions balanced;
  const WindowCorrespondence a = CorrespondWindow(s.left, s.right, inner, balanced,
                                                  EstimateColourBalance(s.left, s.right), ws);
  CorrespondenceOptions unbalanced;
  unbalanced.colour_balance = false;
  const WindowCorrespondence b =
      CorrespondWindow(s.left, s.right, inner, unbalanced, ColourBalance{}, ws);
  EXPECT_TRUE(a.accepted());
  EXPECT_NEAR(a.disparity_px, 6.3, 0.15);
  EXPECT_LT(a.error, 0.5 * b.error);
}

TEST(FeatureGroupCorrespondence, PeriodicStructureIsAmbiguous) {
  cv::Mat right(kHeight, kWidth, CV_8UC3), left;
  for (int c = 0; c < kWidth; ++c)
    right.col(c).setTo(c % 8 < 4 ? cv::Scalar(30, 30, 30) : cv::Scalar(220, 220, 220));
  cv::warpAffine(right, left, cv::Matx23d(1, 0, 3, 0, 1, 0), right.size(), cv::INTER_NEAREST,
                 cv::BORDER_REFLECT);
  const cv::Rect window(40, 40, 24, 20);
  CorrespondenceWorkspace ws;
  const WindowCorrespondence r =
      CorrespondWindow(left, right, window, CorrespondenceOptions{}, ColourBalance{}, ws);
  EXPECT_EQ(r.status, CorrespondenceStatus::kAmbiguous);
}

TEST(FeatureGroupCorrespondence, UnmatchableWindowHasTooHighAnError) {
  // A red object in the right image that the left camera does not see
  // (occluded): nothing in the left band resembles it.
  const cv::Mat left = Texture(kHeight, kWidth, 4);
  cv::Mat right = left.clone();
  right(cv::Rect(20, 30, 30, 30)).setTo(cv::Scalar(20, 20, 230));
  CorrespondenceWorkspace ws;
  const WindowCorrespondence r = CorrespondWindow(left, right, cv::Rect(20, 30, 30, 30),
                                                  CorrespondenceOptions{}, ColourBalance{}, ws);
  EXPECT_EQ(r.status, CorrespondenceStatus::kErrorTooHigh);
}

TEST(FeatureGroupCorrespondence, WindowAtTheRightEdgeHasNoRoom) {
  const Scene s = MakeScene(4);
  CorrespondenceWorkspace ws;
  CorrespondenceOptions options;
  options.min_disparity_px = 1;
  const WindowCorrespondence r = CorrespondWindow(
      s.left, s.right, cv::Rect(kWidth - 20, 10, 20, 10), options, ColourBalance{}, ws);
  EXPECT_EQ(r.status, CorrespondenceStatus::kNoRoom);
}

TEST(FeatureGroupCorrespondence, DisparityBoundLimitsTheSearch) {
  const Scene s = MakeScene(12.0);
  const cv::Rect inner(s.window.x + 2, s.window.y + 2, 30, 26);
  CorrespondenceOptions options;
  options.max_disparity_px = 8;  // the true match is out of range
  CorrespondenceWorkspace ws;
  const WindowCorrespondence r =
      CorrespondWindow(s.left, s.right, inner, options, ColourBalance{}, ws);
  EXPECT_LE(r.disparity_whole_px, 8);
  EXPECT_FALSE(r.accepted() && std::abs(r.disparity_px - 12.0) < 1.0);
}

TEST(FeatureGroupCorrespondence, RefusesBadInput) {
  const Scene s = MakeScene(4);
  std::vector<WindowCorrespondence> out;
  CorrespondenceWorkspace ws;
  const cv::Rect outside(150, 100, 20, 30);
  EXPECT_THROW(CorrespondWindows(s.left, s.right, std::span<const cv::Rect>(&outside, 1),
                                 CorrespondenceOptions{}, out, ws),
               std::invalid_argument);
  cv::Mat gray(kHeight, kWidth, CV_8UC1);
  EXPECT_THROW(CorrespondWindows(gray, gray, {}, CorrespondenceOptions{}, out, ws),
               std::invalid_argument);
  CorrespondenceOptions bad;
  bad.max_uniqueness_ratio = 0;
  EXPECT_NE(bad.Check().find("max_uniqueness_ratio"), std::string::npos);
}

}  // namespace
}  // namespace raven
