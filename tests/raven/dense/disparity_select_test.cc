// Winner selection on hand-made and random aggregated costs: the winner and
// its subpixel vertex, uniqueness, band edges, the right image's winners
// against brute force, and the left-right check's two kinds of failure.
#include "raven/dense/disparity_select.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace raven::dense {
namespace {

struct Fixture {
  SgmProblem problem;
  std::vector<uint16_t> sum;
  std::vector<int16_t> bands;
  cv::Mat guide;
  cv::Mat disparity, winner, status, right;
  std::vector<int16_t> scratch;

  Fixture(int w, int h, int lanes, int min_d, int max_d, int paths) {
    guide = cv::Mat::zeros(h, w, CV_8UC1);
    problem.width = w;
    problem.height = h;
    problem.lanes = lanes;
    problem.min_disparity = min_d;
    problem.max_disparity = max_d;
    problem.paths = paths;
    problem.guide = guide.data;
    problem.guide_step = guide.step[0];
    problem.p2_by_gradient.fill(50);
    sum.assign(static_cast<size_t>(w) * h * lanes, static_cast<uint16_t>(paths * 255));
    disparity.create(h, w, CV_32FC1);
    winner.create(h, w, CV_16SC1);
    status.create(h, w, CV_8UC1);
    right.create(h, w, CV_16SC1);
  }
  uint16_t& S(int x, int y, int k) { return sum[(static_cast<size_t>(y) * problem.width + x) * problem.lanes + k]; }
  void Select(Subpixel subpixel, int uniqueness, bool with_right) {
    SelectParams params;
    params.subpixel = subpixel;
    params.uniqueness_percent = uniqueness;
    SelectRows(sum.data(), problem, params, 0, problem.height, disparity, winner, status,
               with_right ? &right : nullptr, scratch);
  }
  PixelStatus Status(int x, int y) const { return static_cast<PixelStatus>(status.at<uint8_t>(y, x)); }
};

TEST(SelectRows, WinnerAndSubpixelVertex) {
  Fixture f(40, 1, 16, 0, 15, 4);
  // Pixel 20: costs 100, 40, 70 around d = 5 (all other lanes 300).
  for (int k = 0; k < 16; ++k) f.S(20, 0, k) = 300;
  f.S(20, 0, 4) = 100;
  f.S(20, 0, 5) = 40;
  f.S(20, 0, 6) = 70;
  f.Select(Subpixel::kNone, 0, false);
  EXPECT_EQ(f.winner.at<int16_t>(0, 20), 5);
  EXPECT_FLOAT_EQ(f.disparity.at<float>(0, 20), 5.0f);
  f.Select(Subpixel::kParabola, 0, false);
  // Parabola: (100 - 70) / (2 (100 + 70 - 80)) = 1/6 towards the cheaper side.
  EXPECT_NEAR(f.disparity.at<float>(0, 20), 5.0f + 1.0f / 6.0f, 1e-5);
  f.Select(Subpixel::kEquiangular, 0, false);
  // Equal slopes: (100 - 70) / (2 max(60, 30)) = 0.25, again towards d + 1.
  EXPECT_NEAR(f.disparity.at<float>(0, 20), 5.25f, 1e-5);
  EXPECT_EQ(f.Status(20, 0), PixelStatus::kValid);
  // Untouched pixels have only saturated lanes: no candidate.
  EXPECT_EQ(f.Status(3, 0), PixelStatus::kNoCandidate);
  EXPECT_TRUE(std::isinf(f.disparity.at<float>(0, 3)));
  EXPECT_EQ(f.winner.at<int16_t>(0, 3), kNoDisparity);
}

TEST(SelectRows, TiesGoToTheSmallestDisparityKeyedOrNot) {
  // 16 lanes with 4 paths take the packed-key path; 80 lanes with 8 paths
  // the plain one. Both must agree with a brute-force search.
  for (const auto& [lanes, paths] : {std::pair{16, 4}, std::pair{80, 8}, std::pair{64, 4}, std::pair{32, 8}}) {
    Fixture f(97, 3, lanes, 0, lanes - 1, paths);
    std::mt19937 rng(lanes + paths);
    std::uniform_int_distribution<int> cost(0, 40);  // many ties
    for (uint16_t& s : f.sum) s = static_cast<uint16_t>(cost(rng));
    f.Select(Subpixel::kNone, 0, false);
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 97; ++x) {
        int best = 1 << 20, k_best = -1;
        for (int k = 0; k < lanes; ++k)
          if (f.S(x, y, k) < best) {
            best = f.S(x, y, k);
            k_best = k;
          }
        ASSERT_EQ(f.winner.at<int16_t>(y, x), k_best) << "lanes " << lanes << " x " << x;
      }
  }
}

TEST(SelectRows, UniquenessRejectsADistantNearTie) {
  Fixture f(30, 1, 16, 0, 15, 4);
  for (int k = 0; k < 16; ++k) f.S(10, 0, k) = f.S(11, 0, k) = 500;
  f.S(10, 0, 3) = 100;
  f.S(10, 0, 4) = 101;  // the neighbour of the winner does not count
  f.S(10, 0, 12) = 200;
  f.S(11, 0, 3) = 100;
  f.S(11, 0, 12) = 103;  // within 5 % of the winner, 9 disparities away
  f.Select(Subpixel::kNone, 5, false);
  EXPECT_EQ(f.Status(10, 0), PixelStatus::kValid);
  EXPECT_EQ(f.Status(11, 0), PixelStatus::kNotUnique);
  EXPECT_EQ(f.winner.at<int16_t>(0, 11), 3);
  f.Select(Subpixel::kNone, 0, false);
  EXPECT_EQ(f.Status(11, 0), PixelStatus::kValid);
}

TEST(SelectRows, WinnerOnABandEdgeIsNotTrusted) {
  Fixture f(30, 1, 16, 0, 60, 2);
  f.bands.assign(30, 20);
  f.problem.band_base = f.bands.data();
  for (int x = 25; x < 28; ++x)
    for (int k = 0; k < 16; ++k) f.S(x, 0, k) = static_cast<uint16_t>(100 + 5 * std::abs(k - 7));
  f.S(25, 0, 0) = 10;   // lowest at the band's first disparity, 20 > min 0
  f.S(26, 0, 15) = 10;  // at its last, 35 < max 60
  f.Select(Subpixel::kEquiangular, 0, false);
  EXPECT_EQ(f.Status(25, 0), PixelStatus::kBandEdge);
  EXPECT_EQ(f.Status(26, 0), PixelStatus::kBandEdge);
  EXPECT_EQ(f.Status(27, 0), PixelStatus::kValid);
  EXPECT_FLOAT_EQ(f.disparity.at<float>(0, 27), 27.0f);
  // A band that starts at the range's minimum may win on its edge.
  f.bands[25] = 0;
  f.Select(Subpixel::kEquiangular, 0, false);
  EXPECT_EQ(f.Status(25, 0), PixelStatus::kValid);
  EXPECT_FLOAT_EQ(f.disparity.at<float>(0, 25), 0.0f);
}

TEST(SelectRows, RightWinnersAreTheSmallestCostSeeingEachRightPixel) {
  for (bool bands : {false, true}) {
    const int w = 83, lanes = 16, max_d = bands ? 50 : 15;
    Fixture f(w, 2, lanes, 0, max_d, 4);
    std::mt19937 rng(bands ? 1 : 2);
    if (bands) {
      std::uniform_int_distribution<int> base(0, max_d);
      f.bands.resize(static_cast<size_t>(w) * 2);
      for (int16_t& b : f.bands) b = static_cast<int16_t>(base(rng));
      f.problem.band_base = f.bands.data();
    }
    std::uniform_int_distribution<int> cost(0, 1000);
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < lanes; ++k) {
          const int d = f.problem.BandBase(x, y) + k;
          // Invalid lanes (no right pixel, beyond the range) stay saturated.
          if (d <= max_d && x - d >= 0) f.S(x, y, k) = static_cast<uint16_t>(cost(rng));
        }
    f.Select(Subpixel::kNone, 0, true);
    for (int y = 0; y < 2; ++y)
      for (int xr = 0; xr < w; ++xr) {
        int best = 1 << 20;
        for (int x = 0; x < w; ++x)
          for (int k = 0; k < lanes; ++k)
            if (x - f.problem.BandBase(x, y) - k == xr) best = std::min<int>(best, f.S(x, y, k));
        const int d = f.right.at<int16_t>(y, xr);
        if (best >= 1020) continue;  // only saturated lanes see it
        ASSERT_NE(d, kNoDisparity) << xr;
        const int x = xr + d;
        ASSERT_GE(x, 0);
        ASSERT_LT(x, w);
        const int k = d - f.problem.BandBase(x, y);
        ASSERT_GE(k, 0);
        ASSERT_LT(k, lanes);
        EXPECT_EQ(f.S(x, y, k), best) << "right pixel " << xr << (bands ? " with bands" : "");
      }
  }
}

TEST(LeftRightCheckRows, OcclusionAndMismatch) {
  cv::Mat winner = (cv::Mat_<int16_t>(1, 6) << 0, 1, 2, 2, 2, 1);
  cv::Mat right = (cv::Mat_<int16_t>(1, 6) << 0, 5, 2, 0, 0, 0);
  cv::Mat disparity(1, 6, CV_32FC1, cv::Scalar(1.0f));
  cv::Mat status(1, 6, CV_8UC1, cv::Scalar(0));
  // x = 3 (d = 2) -> right 1, whose winner 5 > 2: something nearer hides it.
  // x = 4 (d = 2) -> right 2, winner 2: consistent.
  // x = 5 (d = 1) -> right 4, winner 0 < 1: mismatch.
  LeftRightCheckRows(winner, right, 0, 0, 1, disparity, status);
  EXPECT_EQ(status.at<uint8_t>(0, 3), static_cast<uint8_t>(PixelStatus::kOccluded));
  EXPECT_EQ(status.at<uint8_t>(0, 4), static_cast<uint8_t>(PixelStatus::kValid));
  EXPECT_EQ(status.at<uint8_t>(0, 5), static_cast<uint8_t>(PixelStatus::kMismatch));
  EXPECT_TRUE(std::isinf(disparity.at<float>(0, 3)));
  EXPECT_FLOAT_EQ(disparity.at<float>(0, 4), 1.0f);
  // With tolerance 1, x = 5 passes (|0 - 1| <= 1).
  status.setTo(0);
  disparity.setTo(1.0f);
  LeftRightCheckRows(winner, right, 1, 0, 1, disparity, status);
  EXPECT_EQ(status.at<uint8_t>(0, 5), static_cast<uint8_t>(PixelStatus::kValid));
}

}  // namespace
}  // namespace raven::dense
