#include "raven/cluster/subpixel_edges.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

namespace raven {
namespace {

const cv::Vec3b kBackground(60, 140, 90);  // BGR: a verge green
const cv::Vec3b kFace(40, 30, 200);        // a sign's red

// Each pixel's colour is the area-weighted mix of the face and the
// background, the face being the axis-aligned rectangle [x0, x1) x [y0, y1)
// in pixel-edge coordinates (pixel (c, r) covers [c, c + 1) x [r, r + 1)),
// plus Gaussian sensor noise of `noise` levels per channel.
cv::Mat RectangleImage(double x0, double y0, double x1, double y1, double noise, uint32_t seed) {
  cv::Mat image(40, 50, CV_8UC3);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      const double cover_x = std::clamp(std::min<double>(c + 1, x1) - std::max<double>(c, x0), 0.0, 1.0);
      const double cover_y = std::clamp(std::min<double>(r + 1, y1) - std::max<double>(r, y0), 0.0, 1.0);
      const double a = cover_x * cover_y;
      cv::Vec3b& p = image.at<cv::Vec3b>(r, c);
      for (int k = 0; k < 3; ++k)
        p[k] = cv::saturate_cast<uint8_t>(a * kFace[k] + (1 - a) * kBackground[k] + (noise > 0 ? n(rng) : 0));
    }
  }
  return image;
}

// The whole-pixel box a colour fit finds: the pixels at least half covered.
cv::Rect WholePixelBox(double x0, double y0, double x1, double y1) {
  const int c0 = static_cast<int>(std::floor(x0 + 0.5)), c1 = static_cast<int>(std::ceil(x1 - 0.5));
  const int r0 = static_cast<int>(std::floor(y0 + 0.5)), r1 = static_cast<int>(std::ceil(y1 - 0.5));
  return {c0, r0, c1 - c0, r1 - r0};
}

// A box (x, y, width, height) covers pixels x .. x + width - 1, that is
// [x, x + width) in the coordinates above: the rectangle [x0, x1) is the
// box (x0, width x1 - x0).
struct Expected {
  double x, y, width, height;
};
Expected ExpectedBox(double x0, double y0, double x1, double y1) { return {x0, y0, x1 - x0, y1 - y0}; }

TEST(SubpixelEdges, PlacesARectanglesEdgesBetweenPixels) {
  // Edges at every quarter pixel; without noise each edge within 0.02 px
  // (the 8-bit rounding of the mixed colours).
  for (double f = 0.0; f < 1.0; f += 0.25) {
    const double x0 = 12.3 + f, y0 = 10.6 - f, x1 = 21.1 + 0.5 * f, y1 = 17.45 + f;
    const cv::Mat image = RectangleImage(x0, y0, x1, y1, 0.0, 1);
    const cv::Rect box = WholePixelBox(x0, y0, x1, y1);
    const SubpixelEdges e = RefineWindowEdges(image, box, {});
    const Expected want = ExpectedBox(x0, y0, x1, y1);
    EXPECT_EQ(e.edges_moved, 4) << f;
    EXPECT_NEAR(e.box.x, want.x, 0.02) << f;
    EXPECT_NEAR(e.box.y, want.y, 0.02) << f;
    EXPECT_NEAR(e.box.width, want.width, 0.03) << f;
    EXPECT_NEAR(e.box.height, want.height, 0.03) << f;
  }
}

TEST(SubpixelEdges, HalvesTheSizeErrorUnderSensorNoise) {
  // A small target (5-7 px, as a sign at 160x120) under 3 levels of noise:
  // the refined size's error is well under the whole-pixel box's.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double whole = 0, refined = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const double x0 = 15 + u(rng), y0 = 12 + u(rng);
    const double x1 = x0 + 5 + 2 * u(rng), y1 = y0 + 5 + 2 * u(rng);
    const cv::Mat image = RectangleImage(x0, y0, x1, y1, 3.0, 100 + t);
    const cv::Rect box = WholePixelBox(x0, y0, x1, y1);
    const SubpixelEdges e = RefineWindowEdges(image, box, {});
    const Expected want = ExpectedBox(x0, y0, x1, y1);
    whole += std::abs(box.width - want.width) + std::abs(box.height - want.height);
    refined += std::abs(e.box.width - want.width) + std::abs(e.box.height - want.height);
  }
  whole /= 2 * trials;
  refined /= 2 * trials;
  std::printf("mean |size error|, px: whole-pixel box %.3f, refined %.3f\n", whole, refined);
  EXPECT_GT(whole, 0.2);  // the whole-pixel box misses by a quarter pixel on average
  EXPECT_LT(refined, 0.5 * whole) << "whole " << whole << " refined " << refined;
}

TEST(SubpixelEdges, ADiscsEdgesAreWhereItReachesFarthest) {
  // A disc of radius 4.3 px: its box from the refined edges is the disc's
  // diameter within a quarter pixel (the extreme columns, not the mean).
  cv::Mat image(30, 30, CV_8UC3);
  const double cx = 14.7, cy = 15.2, radius = 4.3;
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      int inside = 0;
      for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
          const double x = c + (sx + 0.5) / 8, y = r + (sy + 0.5) / 8;
          inside += (x - cx) * (x - cx) + (y - cy) * (y - cy) < radius * radius;
        }
      const double a = inside / 64.0;
      cv::Vec3b& p = image.at<cv::Vec3b>(r, c);
      for (int k = 0; k < 3; ++k) p[k] = cv::saturate_cast<uint8_t>(a * kFace[k] + (1 - a) * kBackground[k]);
    }
  }
  const cv::Rect box = WholePixelBox(cx - radius, cy - radius, cx + radius, cy + radius);
  const SubpixelEdges e = RefineWindowEdges(image, box, {});
  EXPECT_EQ(e.edges_moved, 4);
  EXPECT_NEAR(e.box.width, 2 * radius, 0.25);
  EXPECT_NEAR(e.box.height, 2 * radius, 0.25);
  EXPECT_LT(std::abs(e.box.width - 2 * radius), std::abs(box.width - 2 * radius));
}

TEST(SubpixelEdges, LeavesEdgesWithoutContrastOrRoomWhereTheyAre) {
  // Off, at the image's border, on a uniform image, and on a box too thin.
  const cv::Mat image = RectangleImage(0.3, 10.6, 9.4, 17.2, 0.0, 1);
  const cv::Rect box = WholePixelBox(0.3, 10.6, 9.4, 17.2);
  SubpixelEdgeOptions off;
  off.enabled = false;
  EXPECT_EQ(RefineWindowEdges(image, box, off).edges_moved, 0);
  const SubpixelEdges e = RefineWindowEdges(image, box, {});
  EXPECT_EQ(e.edges_moved, 3);  // the left edge has no background two pixels out
  EXPECT_DOUBLE_EQ(e.box.x, box.x);
  const cv::Mat uniform(20, 20, CV_8UC3, cv::Scalar(kBackground));
  const SubpixelEdges none = RefineWindowEdges(uniform, cv::Rect(5, 5, 6, 6), {});
  EXPECT_EQ(none.edges_moved, 0);
  EXPECT_EQ(none.box, cv::Rect2d(5, 5, 6, 6));
  const cv::Mat thin = RectangleImage(10, 10.5, 11.8, 20.5, 0.0, 1);
  // Two columns wide: its left and right edges stay; its top and bottom move.
  const SubpixelEdges t = RefineWindowEdges(thin, cv::Rect(10, 11, 2, 10), {});
  EXPECT_EQ(t.edges_moved, 2);
  EXPECT_DOUBLE_EQ(t.box.x, 10);
  EXPECT_DOUBLE_EQ(t.box.width, 2);
}

TEST(SubpixelEdges, RejectsBadArguments) {
  const cv::Mat image(20, 20, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(RefineWindowEdges(image, cv::Rect(15, 15, 10, 10), {}), std::invalid_argument);
  EXPECT_THROW(RefineWindowEdges(image, cv::Rect(5, 5, 0, 3), {}), std::invalid_argument);
  EXPECT_THROW(RefineWindowEdges(cv::Mat(20, 20, CV_8UC1), cv::Rect(5, 5, 3, 3), {}),
               std::invalid_argument);
  SubpixelEdgeOptions bad;
  bad.extreme = 0;
  EXPECT_FALSE(bad.Check().empty());
  bad = {};
  bad.min_side_px = 2;
  EXPECT_FALSE(bad.Check().empty());
  EXPECT_TRUE(SubpixelEdgeOptions{}.Check().empty());
}

}  // namespace
}  // namespace raven
