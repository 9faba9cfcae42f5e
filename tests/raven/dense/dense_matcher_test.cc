// The whole matcher on pairs with known disparities: accuracy on planes,
// occlusion filling, the left-reference sign convention, independence of the
// thread count, warm reuse of buffers, and its argument checks.
#include "raven/dense/dense_matcher.h"

#include <cmath>
#include <cstring>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "raven/dense/disparity_select.h"
#include "synthetic_stereo.h"

namespace raven::dense {
namespace {

using testing::MakePlanes;
using testing::SyntheticPair;

// Share of truth pixels (where mask, if given, is set) whose estimate is
// within tolerance.
double ShareWithin(const cv::Mat& estimate, const cv::Mat& truth, double tolerance, const cv::Mat& mask = {}) {
  int n = 0, good = 0;
  for (int y = 0; y < truth.rows; ++y)
    for (int x = 0; x < truth.cols; ++x) {
      if (!mask.empty() && !mask.at<uint8_t>(y, x)) continue;
      ++n;
      const float e = estimate.at<float>(y, x);
      if (std::isfinite(e) && std::abs(e - truth.at<float>(y, x)) <= tolerance) ++good;
    }
  return n ? static_cast<double>(good) / n : 0.0;
}

bool SameBits(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0) return false;
  return true;
}

DenseOptions SmallOptions(int max_disparity) {
  DenseOptions o;
  o.max_disparity = max_disparity;
  return o;
}

TEST(DenseMatcher, FrontoParallelPlaneAtSubpixelDisparity) {
  // Right pixel xr shows the surface point at u = xr + 9.3: disparity 9.3.
  const SyntheticPair p = MakePlanes(160, 96, 9.3, 9.3, {}, 7);
  for (int levels : {0, 1}) {
    DenseOptions o = SmallOptions(47);
    o.pyramid_levels = levels;
    DenseMatcher matcher(o);
    const DenseResult r = matcher.Compute(p.left, p.right);
    ASSERT_EQ(r.disparity_px.type(), CV_32FC1);
    ASSERT_EQ(r.disparity_px.size(), p.left.size());
    EXPECT_EQ(r.stats.levels, levels + 1);
    // Away from the left border, where x < d has no match at all.
    const cv::Rect inner(16, 4, 160 - 20, 96 - 8);
    EXPECT_GT(ShareWithin(r.disparity_px(inner), p.truth(inner), 0.5), 0.97) << levels << " coarse levels";
    EXPECT_GT(ShareWithin(r.disparity_px(inner), p.truth(inner), 0.25), 0.70) << levels << " coarse levels";
  }
}

TEST(DenseMatcher, ForegroundOcclusionIsFilledWithBackground) {
  // Foreground at 24 px in front of a background at 6 px: the 18 columns
  // left of the foreground are hidden from the right camera.
  const cv::Rect fg(70, 20, 50, 40);
  const SyntheticPair p = MakePlanes(192, 80, 6.0, 24.0, fg, 11);
  DenseMatcher matcher(SmallOptions(47));
  const DenseResult r = matcher.Compute(p.left, p.right);
  cv::Mat fg_mask = cv::Mat::zeros(p.left.size(), CV_8UC1);
  fg_mask(cv::Rect(fg.x + 3, fg.y + 3, fg.width - 6, fg.height - 6)).setTo(255);
  EXPECT_GT(ShareWithin(r.disparity_px, p.truth, 1.0, fg_mask), 0.95);
  // The occluded strip: rejected by the left-right check, then filled from
  // its background side.
  EXPECT_GT(cv::countNonZero(p.occluded), 500);
  EXPECT_GT(ShareWithin(r.disparity_px, p.truth, 1.0, p.occluded), 0.85);
  EXPECT_GT(r.stats.occluded + r.stats.mismatch, 300);
  EXPECT_GT(r.stats.filled, 300);
  // Everything has a value after filling.
  EXPECT_EQ(ShareWithin(r.disparity_px, r.disparity_px, 0.0), 1.0);

  // Without filling the strip stays unknown (+inf, as in the PFM).
  DenseOptions no_fill = SmallOptions(47);
  no_fill.hole_fill = HoleFill::kNone;
  DenseMatcher unfilled(no_fill);
  const DenseResult u = unfilled.Compute(p.left, p.right);
  int unknown_in_strip = 0, total_unknown = 0;
  for (int y = 0; y < u.disparity_px.rows; ++y)
    for (int x = 0; x < u.disparity_px.cols; ++x) {
      const float d = u.disparity_px.at<float>(y, x);
      if (std::isfinite(d)) continue;
      EXPECT_TRUE(std::isinf(d) && d > 0);
      ++total_unknown;
      if (p.occluded.at<uint8_t>(y, x)) ++unknown_in_strip;
    }
  EXPECT_GT(unknown_in_strip, cv::countNonZero(p.occluded) / 2);
  EXPECT_EQ(u.stats.filled, 0);
  EXPECT_GT(total_unknown, 0);
}

TEST(DenseMatcher, DisparityIsPositiveLeftReference) {
  // Content at left column x is drawn at right column x - 12.
  const SyntheticPair p = MakePlanes(128, 64, 12.0, 12.0, {}, 3);
  DenseOptions o = SmallOptions(31);
  o.pyramid_levels = 0;
  DenseMatcher matcher(o);
  const DenseResult r = matcher.Compute(p.left, p.right);
  EXPECT_NEAR(r.disparity_px.at<float>(32, 80), 12.0f, 0.3f);
  // Columns left of the disparity see nothing in the right image: no
  // candidate before filling (they get the nearest surface's value).
  EXPECT_EQ(r.status.at<uint8_t>(32, 0), static_cast<uint8_t>(PixelStatus::kFilled));
}

TEST(DenseMatcher, SameResultForAnyThreadCount) {
  const SyntheticPair p = MakePlanes(203, 77, 5.5, 17.25, cv::Rect(60, 10, 70, 40), 5);
  for (int paths : {4, 8}) {
    for (int band_paths : {2, 8}) {
      cv::Mat first;
      for (int threads : {1, 2, 3, 5}) {
        DenseOptions o = SmallOptions(40);
        o.paths = paths;
        o.band_paths = band_paths;
        o.pyramid_levels = 1;
        o.threads = threads;
        DenseMatcher matcher(o);
        const DenseResult r = matcher.Compute(p.left, p.right);
        if (first.empty())
          first = r.disparity_px.clone();
        else
          EXPECT_TRUE(SameBits(first, r.disparity_px))
              << threads << " threads, " << paths << " paths, " << band_paths << " band paths";
      }
    }
  }
}

TEST(DenseMatcher, WarmComputeReusesBuffersAndRepeats) {
  const SyntheticPair p = MakePlanes(150, 70, 8.0, 20.0, cv::Rect(50, 15, 40, 30), 9);
  DenseOptions o = SmallOptions(40);
  o.threads = 2;
  DenseMatcher matcher(o);
  DenseResult r;
  matcher.Compute(p.left, p.right, r);
  const cv::Mat first = r.disparity_px.clone();
  const uchar* data = r.disparity_px.data;
  matcher.Compute(p.left, p.right, r);
  EXPECT_EQ(r.disparity_px.data, data);
  EXPECT_TRUE(SameBits(first, r.disparity_px));
  // A new size re-prepares, and the old size still works afterwards.
  const SyntheticPair q = MakePlanes(97, 41, 4.0, 4.0, {}, 2);
  matcher.Compute(q.left, q.right, r);
  EXPECT_EQ(r.disparity_px.size(), cv::Size(97, 41));
  matcher.Compute(p.left, p.right, r);
  EXPECT_TRUE(SameBits(first, r.disparity_px));
}

TEST(DenseMatcher, ColourAndGrayInputAgree) {
  const SyntheticPair p = MakePlanes(120, 60, 7.0, 7.0, {}, 4);
  cv::Mat lc, rc;
  cv::cvtColor(p.left, lc, cv::COLOR_GRAY2BGR);
  cv::cvtColor(p.right, rc, cv::COLOR_GRAY2BGR);
  DenseMatcher matcher(SmallOptions(31));
  EXPECT_TRUE(SameBits(matcher.Compute(p.left, p.right).disparity_px, matcher.Compute(lc, rc).disparity_px));
}

TEST(DenseMatcher, RejectsBadImages) {
  DenseMatcher matcher(SmallOptions(15));
  cv::Mat a(20, 30, CV_8UC1, cv::Scalar(1)), b(20, 31, CV_8UC1, cv::Scalar(1)), c(20, 30, CV_16UC1);
  EXPECT_THROW(matcher.Compute(a, b), std::invalid_argument);
  EXPECT_THROW(matcher.Compute(a, c), std::invalid_argument);
  EXPECT_THROW(matcher.Compute(cv::Mat(), cv::Mat()), std::invalid_argument);
}

TEST(DenseMatcher, TinyImagesWork) {
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(3, 2), cv::Size(17, 1), cv::Size(1, 9)}) {
    cv::Mat l(size, CV_8UC1), r(size, CV_8UC1);
    cv::randu(l, 0, 255);
    cv::randu(r, 0, 255);
    DenseMatcher matcher(SmallOptions(70));
    const DenseResult out = matcher.Compute(l, r);
    EXPECT_EQ(out.disparity_px.size(), size);
  }
}

TEST(DenseOptions, CheckNamesTheBadField) {
  EXPECT_EQ(DenseOptions{}.Check(), "");
  const auto error = [](auto mutate) {
    DenseOptions o;
    mutate(o);
    return o.Check();
  };
  EXPECT_NE(error([](DenseOptions& o) { o.census_width = 8; }).find("census"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.census_width = 11; o.census_height = 7; }).find("64"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.p2 = 250; }).find("p2"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.p1 = 50; o.p2 = 40; }).find("p2"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.paths = 6; }).find("paths"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.band_paths = 3; }).find("band_paths"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.max_disparity = -1; }).find("max_disparity"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.band_px = 20; }).find("band_px"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.threads = 0; }).find("threads"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.uniqueness_percent = 100; }).find("uniqueness"), std::string::npos);
  EXPECT_NE(error([](DenseOptions& o) { o.lr_tolerance_px = -2; }).find("lr_tolerance"), std::string::npos);
  DenseOptions bad;
  bad.paths = 5;
  EXPECT_THROW(DenseMatcher{bad}, std::invalid_argument);
}

TEST(DenseOptions, NamesRoundTrip) {
  for (Subpixel s : {Subpixel::kNone, Subpixel::kParabola, Subpixel::kEquiangular})
    EXPECT_EQ(ParseSubpixel(SubpixelName(s)), s);
  for (HoleFill h : {HoleFill::kNone, HoleFill::kBackground}) EXPECT_EQ(ParseHoleFill(HoleFillName(h)), h);
  EXPECT_THROW(ParseSubpixel("cubic"), std::invalid_argument);
  EXPECT_THROW(ParseHoleFill("median"), std::invalid_argument);
}

TEST(DenseMatcher, LevelsFollowTheRange) {
  DenseOptions o;
  o.max_disparity = 127;
  EXPECT_EQ(DenseMatcher(o).LevelsFor(640, 480), 2);  // 128 -> 64 disparities
  o.max_disparity = 255;
  EXPECT_EQ(DenseMatcher(o).LevelsFor(1282, 1110), 3);
  o.max_disparity = 15;
  EXPECT_EQ(DenseMatcher(o).LevelsFor(640, 480), 1);  // one band holds it all
  o.max_disparity = 127;
  o.pyramid_levels = 0;
  EXPECT_EQ(DenseMatcher(o).LevelsFor(640, 480), 1);
  o.pyramid_levels = 4;
  EXPECT_EQ(DenseMatcher(o).LevelsFor(40, 20), 2);  // no level below 16x8
}

}  // namespace
}  // namespace raven::dense
