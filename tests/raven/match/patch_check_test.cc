// The patch check (match/patch_check.h) on synthetic pairs: a band can match
// where the pixels do not, and then the band's rival is the better match in
// two dimensions.
#include "raven/match/patch_check.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace raven {
namespace {

constexpr int kWidth = 160, kHeight = 120;

cv::Mat Texture(uint64_t seed) {
  cv::Mat image(kHeight, kWidth, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 20, 236);
  return image;
}

// The left image of a scene at one disparity everywhere: left(x + d) = right(x).
cv::Mat ShiftedLeft(const cv::Mat& right, int disparity) {
  cv::Mat left = Texture(99);
  right.colRange(0, kWidth - disparity).copyTo(left.colRange(disparity, kWidth));
  return left;
}

TEST(PatchCheck, ThePatchDistanceIsZeroAtTheTrueDisparityAndOnlyThere) {
  const cv::Mat right = Texture(1);
  const cv::Mat left = ShiftedLeft(right, 7);
  const cv::Rect window(30, 40, 9, 6);
  EXPECT_DOUBLE_EQ(PatchColourDistance(left, right, window, 7.0, ColourBalance{}), 0.0);
  EXPECT_GT(PatchColourDistance(left, right, window, 6.0, ColourBalance{}), 30.0);
  // Through an identity registration transform: the same reads.
  const cv::Matx23d identity(1, 0, 0, 0, 1, 0);
  EXPECT_NEAR(PatchColourDistance(left, right, window, 7.0, ColourBalance{}, &identity), 0.0, 1e-4);
  EXPECT_NEAR(PatchColourDistance(left, right, window, 6.0, ColourBalance{}, &identity),
              PatchColourDistance(left, right, window, 6.0, ColourBalance{}), 1e-3);
  // The colour balance scales the left values: a left image twice as bright
  // in blue matches once its gain halves blue.
  cv::Mat bright = left.clone();
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      cv::Vec3b& p = bright.at<cv::Vec3b>(y, x);
      p[0] = static_cast<uint8_t>(p[0] / 2);
    }
  ColourBalance gains;
  gains.gain_b = 2.0f;
  const cv::Rect dim(60, 40, 9, 6);
  EXPECT_LT(PatchColourDistance(bright, right, dim, 7.0, gains), 1.0);  // the halving's rounding
  EXPECT_GT(PatchColourDistance(bright, right, dim, 7.0, ColourBalance{}), 20.0);
}

// Between two whole disparities the left values are interpolated along the
// row: on a horizontal ramp, a fractional shift matches exactly.
TEST(PatchCheck, FractionalDisparitiesInterpolateAlongTheRow) {
  cv::Mat right(kHeight, kWidth, CV_8UC3), left(kHeight, kWidth, CV_8UC3);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      right.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(x), 100, static_cast<uint8_t>(200 - x));
      left.at<cv::Vec3b>(y, x) = right.at<cv::Vec3b>(y, x);
    }
  // The same ramp in both: at disparity 2.5 each left value read is the
  // ramp 2.5 columns on, exactly (linear interpolation of a linear ramp),
  // 2.5 levels off in blue and in red.
  const cv::Rect window(40, 10, 12, 5);
  EXPECT_LT(PatchColourDistance(left, right, window, 0.0, ColourBalance{}), 1e-9);
  EXPECT_NEAR(PatchColourDistance(left, right, window, 2.5, ColourBalance{}), 2.5 * std::sqrt(2.0), 1e-4);
}

// The failure it is for: the window's columns, each with its rows in
// reverse order, sit in the left image at a second disparity. Their
// horizontal band (each column averaged over its rows) is the window's
// exactly, so the band matches there at least as well as at the true
// disparity (where the left image carries a little noise) - but the pixels
// do not.
TEST(PatchCheck, ABandMatchWhereThePixelsDoNotFails) {
  const cv::Mat right = Texture(3);
  const int truth = 4, bogus = 25;
  cv::Mat left = ShiftedLeft(right, truth);
  cv::Mat noise(kHeight, kWidth, CV_8UC3);
  cv::RNG(5).fill(noise, cv::RNG::UNIFORM, 0, 9);
  cv::add(left, noise, left);
  const cv::Rect window(50, 60, 8, 6);
  for (int y = 0; y < window.height; ++y)
    for (int x = 0; x < window.width; ++x)
      left.at<cv::Vec3b>(window.y + y, window.x + x + bogus) =
          right.at<cv::Vec3b>(window.y + window.height - 1 - y, window.x + x);
  CorrespondenceWorkspace ws;  // unit gains
  CorrespondenceOptions co;
  co.colour_balance = false;
  const WindowCorrespondence match = CorrespondWindow(left, right, window, co, ColourBalance{}, ws);
  ASSERT_NEAR(match.disparity_px, bogus, 0.5) << "the band prefers the reordered columns";
  ASSERT_TRUE(match.has_rival);
  EXPECT_EQ(match.rival_disparity_px, truth);
  EXPECT_FALSE(PatchAgrees(left, right, window, match.disparity_px, match, PatchCheckOptions{}, ws));
  // Matched at the true disparity, with the bogus one as its rival, it passes.
  WindowCorrespondence right_way = match;
  right_way.rival_disparity_px = bogus;
  EXPECT_TRUE(PatchAgrees(left, right, window, truth, right_way, PatchCheckOptions{}, ws));
  // Off, or with no rival, nothing fails.
  PatchCheckOptions off;
  off.enabled = false;
  EXPECT_TRUE(PatchAgrees(left, right, window, match.disparity_px, match, off, ws));
  WindowCorrespondence unique = match;
  unique.has_rival = false;
  EXPECT_TRUE(PatchAgrees(left, right, window, match.disparity_px, unique, PatchCheckOptions{}, ws));
}

// The margin: a match only slightly better than its rival pixel for pixel
// fails at max_ratio 0.85 (the default) and passes at 1.
TEST(PatchCheck, TheRivalMustBeClearlyWorse) {
  const cv::Mat right = Texture(7);
  cv::Mat left = ShiftedLeft(right, 6);
  const cv::Rect window(20, 30, 10, 8);
  // The rival disparity 16 holds the window's pixels too, a little noisier
  // than at 6.
  right(window).copyTo(left(window + cv::Point(16, 0)));
  cv::Mat noise_own(window.size(), CV_8UC3), noise_rival(window.size(), CV_8UC3);
  cv::RNG(8).fill(noise_own, cv::RNG::UNIFORM, 0, 10);
  cv::RNG(9).fill(noise_rival, cv::RNG::UNIFORM, 0, 11);
  cv::Mat own_region = left(window + cv::Point(6, 0)), rival_region = left(window + cv::Point(16, 0));
  cv::add(own_region, noise_own, own_region);
  cv::add(rival_region, noise_rival, rival_region);
  WindowCorrespondence match;
  match.disparity_px = 6;
  match.has_rival = true;
  match.rival_disparity_px = 16;
  CorrespondenceWorkspace ws;
  const double own = PatchColourDistance(left, right, window, 6, ws.balance);
  const double rival = PatchColourDistance(left, right, window, 16, ws.balance);
  ASSERT_LT(own, rival);
  ASSERT_GT(own, 0.85 * rival);
  EXPECT_FALSE(PatchAgrees(left, right, window, 6, match, PatchCheckOptions{}, ws));
  PatchCheckOptions lenient;
  lenient.max_ratio = 1.0;
  EXPECT_TRUE(PatchAgrees(left, right, window, 6, match, lenient, ws));
}

// A window larger than 64 px a side is sampled on a grid: its mean distance
// is still the whole window's to within a few percent.
TEST(PatchCheck, LargeWindowsAreSampled) {
  cv::Mat right(480, 640, CV_8UC3), left(480, 640, CV_8UC3);
  cv::RNG(21).fill(right, cv::RNG::UNIFORM, 20, 236);
  cv::RNG(22).fill(left, cv::RNG::UNIFORM, 20, 236);
  right.colRange(0, 600).copyTo(left.colRange(40, 640));
  const cv::Rect window(100, 120, 250, 180);
  EXPECT_DOUBLE_EQ(PatchColourDistance(left, right, window, 40.0, ColourBalance{}), 0.0);
  double exact = 0;
  for (int y = window.y; y < window.y + window.height; ++y)
    for (int x = window.x; x < window.x + window.width; ++x) {
      const cv::Vec3b a = left.at<cv::Vec3b>(y, x + 37), b = right.at<cv::Vec3b>(y, x);
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += (a[c] - b[c]) * (a[c] - b[c]);
      exact += std::sqrt(d2);
    }
  exact /= window.area();
  EXPECT_NEAR(PatchColourDistance(left, right, window, 37.0, ColourBalance{}), exact, 0.03 * exact);
}

TEST(PatchCheck, RefusesBadInput) {
  const cv::Mat right = Texture(1), left = Texture(2);
  EXPECT_THROW(PatchColourDistance(left, right, cv::Rect(155, 0, 10, 4), 1.0, ColourBalance{}),
               std::invalid_argument);
  EXPECT_THROW(PatchColourDistance(left, cv::Mat(kHeight, kWidth, CV_8UC1), cv::Rect(0, 0, 4, 4), 1.0,
                                   ColourBalance{}),
               std::invalid_argument);
  EXPECT_THROW(PatchColourDistance(left, right, cv::Rect(0, 0, 4, 4), std::nan(""), ColourBalance{}),
               std::invalid_argument);
  PatchCheckOptions bad;
  bad.max_ratio = 0;
  EXPECT_FALSE(bad.Check().empty());
  CorrespondenceWorkspace ws;
  EXPECT_THROW(PatchAgrees(left, right, cv::Rect(0, 0, 4, 4), 1.0, WindowCorrespondence{}, bad, ws),
               std::invalid_argument);
}

}  // namespace
}  // namespace raven
