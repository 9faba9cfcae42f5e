#include "raven/band/colour_band.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace raven {
namespace {

cv::Mat RandomImage(int rows, int cols, uint32_t seed) {
  cv::Mat image(rows, cols, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  return image;
}

ColourBand BandFromFunction(int n, double offset, double (*f)(double)) {
  ColourBand band;
  band.resize(n);
  for (int i = 0; i < n; ++i) {
    const double t = i - offset;
    band.b[i] = static_cast<float>(f(t));
    band.g[i] = static_cast<float>(f(1.7 * t + 3));
    band.r[i] = static_cast<float>(f(0.6 * t - 5));
  }
  return band;
}

double Smooth(double t) { return 128 + 60 * std::sin(0.21 * t) + 40 * std::cos(0.083 * t + 1); }

// Column sums are exact past the 16-bit partial sums' 257-row blocks: an
// all-white window of 601 rows averages to exactly 255, and random windows of
// 258-603 rows to OpenCV's means.
TEST(ColourBand, TallWindowsSumExactly) {
  const cv::Mat white(601, 7, CV_8UC3, cv::Scalar(255, 255, 255));
  ColourBand band;
  HorizontalColourBand(white, cv::Rect(0, 0, 7, 601), band);
  for (int i = 0; i < band.size(); ++i) {
    EXPECT_EQ(band.b[i], 255.0f);
    EXPECT_EQ(band.g[i], 255.0f);
    EXPECT_EQ(band.r[i], 255.0f);
  }
  for (const int rows : {258, 514, 603}) {
    const cv::Mat image = RandomImage(rows, 9, 5u + rows);
    const cv::Rect rect(1, 0, 8, rows);
    HorizontalColourBand(image, rect, band);
    cv::Mat roi, means;
    image(rect).convertTo(roi, CV_64FC3);
    cv::reduce(roi, means, 0, cv::REDUCE_AVG, CV_64FC3);
    for (int i = 0; i < rect.width; ++i) {
      const cv::Vec3d m = means.at<cv::Vec3d>(0, i);
      EXPECT_NEAR(band.b[i], m[0], 1e-4) << rows;
      EXPECT_NEAR(band.g[i], m[1], 1e-4) << rows;
      EXPECT_NEAR(band.r[i], m[2], 1e-4) << rows;
    }
  }
}

// Awkward sizes on purpose: 1 column, odd widths, a window touching the edge.
TEST(ColourBand, BandsAreTheMeansOpenCvReduceGives) {
  for (auto [rows, cols] : {std::pair{1, 1}, std::pair{3, 7}, std::pair{121, 161}}) {
    const cv::Mat image = RandomImage(rows, cols, 11u * rows + cols);
    const cv::Rect rect(cols / 3, rows / 4, cols - cols / 3, rows - rows / 4);
    ColourBand vertical, horizontal;
    VerticalColourBand(image, rect, vertical);
    HorizontalColourBand(image, rect, horizontal);
    cv::Mat row_means, column_means;
    cv::Mat roi;
    image(rect).convertTo(roi, CV_32FC3);
    cv::reduce(roi, row_means, 1, cv::REDUCE_AVG);     // one value per row
    cv::reduce(roi, column_means, 0, cv::REDUCE_AVG);  // one value per column
    ASSERT_EQ(vertical.size(), rect.height);
    ASSERT_EQ(horizontal.size(), rect.width);
    for (int i = 0; i < rect.height; ++i) {
      const cv::Vec3f m = row_means.at<cv::Vec3f>(i, 0);
      EXPECT_NEAR(vertical.b[i], m[0], 1e-3);
      EXPECT_NEAR(vertical.g[i], m[1], 1e-3);
      EXPECT_NEAR(vertical.r[i], m[2], 1e-3);
    }
    for (int i = 0; i < rect.width; ++i) {
      const cv::Vec3f m = column_means.at<cv::Vec3f>(0, i);
      EXPECT_NEAR(horizontal.b[i], m[0], 1e-3);
      EXPECT_NEAR(horizontal.r[i], m[2], 1e-3);
    }
  }
}

TEST(ColourBand, RefusesBadInput) {
  ColourBand band;
  cv::Mat gray(10, 10, CV_8UC1);
  EXPECT_THROW(VerticalColourBand(gray, {0, 0, 5, 5}, band), std::invalid_argument);
  cv::Mat colour(10, 10, CV_8UC3);
  EXPECT_THROW(HorizontalColourBand(colour, {8, 0, 5, 5}, band), std::invalid_argument);
  EXPECT_THROW(HorizontalColourBand(colour, {0, 0, 0, 5}, band), std::invalid_argument);
}

// The weighted band is the weighted mean of each row, exactly: integer
// sums, the AVX2 path and the scalar loop alike, also for a strip that ends
// at the image's last byte (its rows' last chunk is read from a copy).
TEST(ColourBand, WeightedBandsAreExactWeightedMeans) {
  const cv::Mat image = RandomImage(37, 160, 11);
  std::mt19937 rng(5);
  for (const cv::Rect strip : {cv::Rect(0, 0, 53, 37), cv::Rect(106, 3, 54, 34), cv::Rect(150, 0, 10, 37),
                               cv::Rect(7, 5, 1, 20)}) {
    std::vector<uint8_t> w(strip.width);
    for (auto& v : w) v = static_cast<uint8_t>(rng() % 65);
    w[0] = 64;  // not all zero
    ColourBand fast, scalar;
    WeightedVerticalColourBand(image, strip, w, fast, /*use_avx2=*/true);
    WeightedVerticalColourBand(image, strip, w, scalar, /*use_avx2=*/false);
    ASSERT_EQ(fast.size(), strip.height);
    double total = 0;
    for (uint8_t v : w) total += v;
    for (int i = 0; i < strip.height; ++i) {
      EXPECT_EQ(fast.b[i], scalar.b[i]);
      EXPECT_EQ(fast.g[i], scalar.g[i]);
      EXPECT_EQ(fast.r[i], scalar.r[i]);
      double sum[3] = {0, 0, 0};
      for (int k = 0; k < strip.width; ++k)
        for (int c = 0; c < 3; ++c) sum[c] += w[k] * image.at<cv::Vec3b>(strip.y + i, strip.x + k)[c];
      EXPECT_NEAR(fast.b[i], sum[0] / total, 1e-4);
      EXPECT_NEAR(fast.g[i], sum[1] / total, 1e-4);
      EXPECT_NEAR(fast.r[i], sum[2] / total, 1e-4);
    }
  }
  // Equal weights: the plain band.
  const cv::Rect strip(20, 0, 40, 37);
  ColourBand plain, equal;
  VerticalColourBand(image, strip, plain);
  WeightedVerticalColourBand(image, strip, std::vector<uint8_t>(40, 64), equal);
  for (int i = 0; i < strip.height; ++i) EXPECT_NEAR(equal.g[i], plain.g[i], 1e-4);
}

TEST(ColourBand, WeightedBandRefusesBadWeights) {
  const cv::Mat image = RandomImage(8, 8, 1);
  ColourBand band;
  const cv::Rect strip(0, 0, 4, 8);
  EXPECT_THROW(WeightedVerticalColourBand(image, strip, std::vector<uint8_t>(3, 1), band),
               std::invalid_argument);
  EXPECT_THROW(WeightedVerticalColourBand(image, strip, std::vector<uint8_t>(4, 0), band),
               std::invalid_argument);
  EXPECT_THROW(WeightedVerticalColourBand(image, strip, std::vector<uint8_t>(4, 65), band),
               std::invalid_argument);
  EXPECT_THROW(WeightedVerticalColourBand(image, cv::Rect(6, 0, 4, 8), std::vector<uint8_t>(4, 1), band),
               std::invalid_argument);
}

TEST(ColourCross, FindsAWholeSampleShiftWithZeroError) {
  const ColourBand a = BandFromFunction(40, 0, Smooth);
  const ColourBand b = BandFromFunction(120, 17, Smooth);  // b[i + 17] == a[i]
  ColourCrossOptions options;
  options.min_shift = 0;
  options.max_shift = 80;
  ColourCrossWorkspace ws;
  const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
  ASSERT_TRUE(r.valid);
  EXPECT_EQ(r.shift, 17);
  EXPECT_NEAR(r.error, 0.0, 1e-4);
  EXPECT_NEAR(r.shift_subpx, 17.0, 1e-3);
  EXPECT_EQ(r.overlap, 40);
  EXPECT_GT(r.sharpness, 0.0);
  EXPECT_LT(r.uniqueness_ratio, 0.01);
}

TEST(ColourCross, NegativeShiftsWithPartialOverlap) {
  // Registration slides vertical bands both ways with partial overlap.
  const ColourBand a = BandFromFunction(120, 0, Smooth);
  const ColourBand b = BandFromFunction(120, -6, Smooth);  // b[i - 6] == a[i]
  ColourCrossOptions options;
  options.min_shift = -24;
  options.max_shift = 24;
  options.min_overlap = 60;
  ColourCrossWorkspace ws;
  const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
  ASSERT_TRUE(r.valid);
  EXPECT_EQ(r.shift, -6);
  EXPECT_EQ(r.overlap, 114);
}

class Subpixel : public ::testing::TestWithParam<SubpixelFit> {};

TEST_P(Subpixel, RefinesFractionalShifts) {
  double worst = 0;
  for (double truth = 10.0; truth < 11.0; truth += 0.1) {
    const ColourBand a = BandFromFunction(50, 0, Smooth);
    const ColourBand b = BandFromFunction(150, truth, Smooth);
    ColourCrossOptions options;
    options.max_shift = 100;
    options.subpixel = GetParam();
    ColourCrossWorkspace ws;
    const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
    worst = std::max(worst, std::abs(r.shift_subpx - truth));
  }
  // Either fit beats the thesis's whole-pixel result (worst case 0.5).
  EXPECT_LT(worst, 0.2);
}

INSTANTIATE_TEST_SUITE_P(Fits, Subpixel,
                         ::testing::Values(SubpixelFit::kParabola, SubpixelFit::kEquiangular,
                                           SubpixelFit::kInterpolated),
                         [](const auto& info) {
                           switch (info.param) {
                             case SubpixelFit::kParabola: return "Parabola";
                             case SubpixelFit::kEquiangular: return "Equiangular";
                             default: return "Interpolated";
                           }
                         });

// The interpolated fit lands on the minimum of the interpolated error
// itself, on the side of the lower neighbour and within half a sample of the
// whole shift: on noisy smooth bands, the fit equals the best of a 1e-3 px
// scan of that side (clamped to +-0.5) to 2e-3 px, with an error no higher.
TEST(ColourCross, InterpolatedFitIsTheMinimumOfTheInterpolatedError) {
  std::mt19937 rng(5);
  std::normal_distribution<float> noise(0.0f, 6.0f);
  int interior = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const double truth = 10.0 + 0.37 * trial / 7.0;
    ColourBand a = BandFromFunction(6 + trial % 20, 0, Smooth);
    ColourBand b = BandFromFunction(90, truth, Smooth);
    for (int i = 0; i < b.size(); ++i) {
      b.b[i] += noise(rng);
      b.g[i] += noise(rng);
      b.r[i] += noise(rng);
    }
    ColourCrossOptions options;
    options.max_shift = 90 - a.size() - 1;
    options.min_overlap = a.size();
    options.subpixel = SubpixelFit::kInterpolated;
    ColourCrossWorkspace ws;
    const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
    ASSERT_TRUE(r.valid);
    const int k = r.shift - options.min_shift;
    ASSERT_TRUE(k > 0 && k + 1 < static_cast<int>(ws.errors.size())) << "trial " << trial;
    const double lo0 = ws.errors[k - 1] < ws.errors[k + 1] ? -1.0 : 0.0;
    double best = ws.errors[k], best_d = 0;
    for (int step = 0; step <= 1000; ++step) {
      const double d = lo0 + 1e-3 * step;
      const double e = ColourCrossErrorAt(a, b, r.shift + d, options.min_overlap);
      if (e < best) {
        best = e;
        best_d = d;
      }
    }
    const double expected = r.shift + std::clamp(best_d, -0.5, 0.5);
    EXPECT_NEAR(r.shift_subpx, expected, 2e-3) << "trial " << trial;
    if (std::abs(best_d) < 0.5) {
      EXPECT_LE(ColourCrossErrorAt(a, b, r.shift_subpx, options.min_overlap), best + 1e-4)
          << "trial " << trial;
      ++interior;
    }
  }
  EXPECT_GT(interior, 150);
}

TEST(ColourCross, PeriodicStructureIsAmbiguous) {
  // A picket fence: every period matches equally well.
  auto fence = [](double t) { return 128 + 100 * std::sin(2 * M_PI * t / 8.0); };
  const ColourBand a = BandFromFunction(24, 0, fence);
  const ColourBand b = BandFromFunction(160, 30, fence);
  ColourCrossOptions options;
  options.max_shift = 136;
  ColourCrossWorkspace ws;
  const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
  ASSERT_TRUE(r.valid);
  EXPECT_GT(r.uniqueness_ratio, 0.9);
  EXPECT_EQ((r.rival_shift - r.shift) % 8, 0);
}

TEST(ColourCross, NoShiftWithEnoughOverlapIsInvalid) {
  const ColourBand a = BandFromFunction(30, 0, Smooth);
  const ColourBand b = BandFromFunction(30, 0, Smooth);
  ColourCrossOptions options;
  options.min_shift = 25;
  options.max_shift = 28;
  options.min_overlap = 10;
  ColourCrossWorkspace ws;
  EXPECT_FALSE(ColourCrossOptimize(a, b, options, ws).valid);
  options.max_shift = 10;  // below min_shift
  EXPECT_THROW(ColourCrossOptimize(a, b, options, ws), std::invalid_argument);
}

// The fast error curve equals the reference bit for bit (NaN where the
// reference has NaN) on random bands of awkward lengths and shift ranges.
TEST(ColourCross, FastErrorCurveIsBitExactWithTheReference) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> value(0.0f, 255.0f);
  auto random_band = [&](int n) {
    ColourBand band;
    band.resize(n);
    for (int i = 0; i < n; ++i) {
      band.b[i] = value(rng);
      band.g[i] = value(rng);
      band.r[i] = value(rng);
    }
    return band;
  };
  int compared = 0;
  // Searches over every partial overlap (registration), and searches in
  // which every shift overlaps the whole of a (feature group
  // correspondence: a window against the band from its left edge on),
  // which take their own kernel - with shift counts that are and are not
  // multiples of its 8 lanes, from shift 0 or further on.
  struct Search {
    int na, nb, min_shift, max_shift;
  };
  std::vector<Search> searches;
  for (auto [na, nb] : {std::pair{1, 1}, std::pair{3, 7}, std::pair{5, 5}, std::pair{17, 161},
                        std::pair{40, 1280}, std::pair{121, 121}})
    searches.push_back({na, nb, -na + 1, nb - 1});
  for (const Search& s : {Search{6, 54, 0, 48}, Search{6, 14, 0, 8}, Search{1, 9, 0, 8}, Search{9, 60, 3, 47},
                          Search{23, 100, 0, 77}, Search{4, 30, 0, 13}, Search{64, 300, 5, 200}})
    searches.push_back(s);
  for (const auto [na, nb, min_shift, max_shift] : searches) {
    const ColourBand a = random_band(na), b = random_band(nb);
    ColourCrossOptions options;
    options.min_shift = min_shift;
    options.max_shift = max_shift;
    options.min_overlap = 1;
    std::vector<double> fast, reference;
    std::vector<int> fast_overlaps, reference_overlaps;
    ColourCrossErrors(a, b, options, fast, fast_overlaps);
    ColourCrossErrorsReference(a, b, options, reference, reference_overlaps);
    ASSERT_EQ(fast.size(), reference.size());
    EXPECT_EQ(fast_overlaps, reference_overlaps);
    for (size_t k = 0; k < fast.size(); ++k) {
      if (std::isnan(reference[k])) {
        EXPECT_TRUE(std::isnan(fast[k]));
      } else {
        ASSERT_EQ(fast[k], reference[k]) << "na=" << na << " nb=" << nb << " k=" << k;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 2000);
}

// A textured fronto-parallel wall at a known subpixel disparity: both images
// resampled from one source, so only the matcher's own error remains.
TEST(ColourCross, TexturedWallAtAKnownDisparityWithinATenthOfAPixel) {
  const int width = 160, height = 120;
  cv::Mat source = RandomImage(height, width + 40, 9);
  cv::GaussianBlur(source, source, cv::Size(0, 0), 1.0);
  const cv::Rect window(50, 45, 36, 24);
  double worst = 0;
  for (double disparity = 2.0; disparity < 14.0; disparity += 0.37) {
    cv::Mat right, left;
    // right(x) = source(x + 20), left(x) = source(x + 20 - disparity).
    cv::warpAffine(source, right, cv::Matx23d(1, 0, -20, 0, 1, 0), cv::Size(width, height),
                   cv::INTER_CUBIC);
    cv::warpAffine(source, left, cv::Matx23d(1, 0, disparity - 20, 0, 1, 0),
                   cv::Size(width, height), cv::INTER_CUBIC);
    ColourBand a, b;
    HorizontalColourBand(right, window, a);
    HorizontalColourBand(left, cv::Rect(window.x, window.y, width - window.x, window.height), b);
    ColourCrossOptions options;
    options.max_shift = b.size() - a.size();
    options.min_overlap = a.size();
    ColourCrossWorkspace ws;
    const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
    ASSERT_TRUE(r.valid);
    worst = std::max(worst, std::abs(r.shift_subpx - disparity));
  }
  EXPECT_LT(worst, 0.1);
}

// Feature group correspondence in miniature (3.6): a textured rectangle at a
// known subpixel disparity; the window's horizontal band against the left
// band from the window's left edge to the image's right edge.
TEST(ColourCross, TexturedRectangleAtAKnownDisparity) {
  const int width = 160, height = 120;
  const cv::Mat texture = RandomImage(30, 40, 5);
  cv::Mat blurred;
  cv::GaussianBlur(texture, blurred, cv::Size(0, 0), 1.2);
  for (double disparity : {3.0, 7.4, 12.75}) {
    cv::Mat right(height, width, CV_8UC3, cv::Scalar(90, 120, 100));
    cv::Mat left = right.clone();
    const cv::Rect window(60, 40, 40, 30);
    blurred.copyTo(right(window));
    // Left image: the same rectangle translated right by the disparity.
    cv::Mat moved;
    const cv::Matx23d shift(1, 0, window.x + disparity, 0, 1, window.y);
    cv::warpAffine(blurred, left, shift, left.size(), cv::INTER_CUBIC, cv::BORDER_TRANSPARENT);
    ColourBand a, b;
    HorizontalColourBand(right, window, a);
    HorizontalColourBand(left, cv::Rect(window.x, window.y, width - window.x, window.height), b);
    ColourCrossOptions options;
    options.max_shift = b.size() - a.size();
    options.min_overlap = a.size();
    ColourCrossWorkspace ws;
    const ColourCrossResult r = ColourCrossOptimize(a, b, options, ws);
    ASSERT_TRUE(r.valid);
    // The rectangle's edges are resampled against the background: a bias
    // the wall test above does not have.
    EXPECT_NEAR(r.shift_subpx, disparity, 0.25) << "disparity " << disparity;
  }
}

}  // namespace
}  // namespace raven
