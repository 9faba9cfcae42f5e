// Signatures (thesis 3.8, eq. 3-20, Figures 3.13-3.14) tested by their
// properties: the nominal frequency of known tiles, the level layout of each
// aspect class, invariance to illumination scaling, and the fast FFT path
// against the plain double-precision DFT.
#include <cmath>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "raven/recognition/signature.h"

namespace raven::recognition {
namespace {

constexpr double kSqrt2 = 1.41421356237309504880;

// A r x r tile A + B cos(2 pi (j0 y + k0 x) / r).
std::vector<float> CosineTile(int r, int j0, int k0, double a, double b) {
  std::vector<float> tile(static_cast<size_t>(r) * r);
  for (int y = 0; y < r; ++y)
    for (int x = 0; x < r; ++x)
      tile[y * r + x] = static_cast<float>(a + b * std::cos(2.0 * M_PI * (j0 * y + k0 * x) / r));
  return tile;
}

struct Sinusoid {
  int r, j0, k0;
};

class NominalFrequencyOfSinusoid : public ::testing::TestWithParam<Sinusoid> {};

// A pure (zero-mean) sinusoid's spectrum is one conjugate pair at (j0, k0),
// so eq. 3-20 gives exactly its frequency magnitude over r / sqrt 2.
TEST_P(NominalFrequencyOfSinusoid, EqualsItsFrequencyOverTheMaximum) {
  const auto [r, j0, k0] = GetParam();
  const std::vector<float> tile = CosineTile(r, j0, k0, 0.0, 1.0);
  const double expected = std::sqrt(double(j0 * j0 + k0 * k0)) / (r / kSqrt2);
  // (The tile is float: its values carry ~1e-8 rounding.)
  EXPECT_NEAR(NominalFrequencyReference(tile.data(), r, r), expected, 1e-6);
}

// With a mean level A the DC term joins the denominator:
// F = B |f| / ((r / sqrt 2) (A + B)) -- eq. 3-20 keeps the DC in its sums.
TEST_P(NominalFrequencyOfSinusoid, TheMeanLevelWeighsInTheDenominator) {
  const auto [r, j0, k0] = GetParam();
  const double a = 3.0, b = 1.5;
  const std::vector<float> tile = CosineTile(r, j0, k0, a, b);
  const double expected = b * std::sqrt(double(j0 * j0 + k0 * k0)) / ((r / kSqrt2) * (a + b));
  EXPECT_NEAR(NominalFrequencyReference(tile.data(), r, r), expected, 1e-6);
}

std::string SinusoidName(const ::testing::TestParamInfo<Sinusoid>& info) {
  return "r" + std::to_string(info.param.r) + "_j" + std::to_string(info.param.j0) + "_k" +
         std::to_string(info.param.k0);
}

INSTANTIATE_TEST_SUITE_P(Tiles, NominalFrequencyOfSinusoid,
                         ::testing::Values(Sinusoid{2, 0, 1}, Sinusoid{2, 1, 0}, Sinusoid{2, 1, 1},
                                           Sinusoid{4, 0, 1}, Sinusoid{4, 1, 1}, Sinusoid{4, 2, 2},
                                           Sinusoid{8, 1, 3}, Sinusoid{8, 4, 0}, Sinusoid{16, 2, 5},
                                           Sinusoid{16, 8, 8}, Sinusoid{16, 0, 1}),
                         SinusoidName);

TEST(NominalFrequency, FlatAndZeroTilesHaveZeroFrequency) {
  for (int r : {2, 4, 8, 16}) {
    const std::vector<float> flat(static_cast<size_t>(r) * r, 117.0f), zero(static_cast<size_t>(r) * r, 0.0f);
    EXPECT_NEAR(NominalFrequencyReference(flat.data(), r, r), 0.0, 1e-12) << r;
    EXPECT_EQ(NominalFrequencyReference(zero.data(), r, r), 0.0) << r;
  }
}

TEST(NominalFrequency, RejectsSizesThatAreNotPowersOfTwo) {
  const std::vector<float> tile(36, 1.0f);
  EXPECT_THROW(NominalFrequencyReference(tile.data(), 6, 6), std::invalid_argument);
  EXPECT_THROW(NominalFrequencyReference(tile.data(), 1, 1), std::invalid_argument);
}

// ---- Aspect classes and level layout (Figure 3.14) ----------------------

struct LayoutCase {
  AspectClass aspect;
  int width, height;
  std::vector<std::array<int, 4>> levels;  // tile_px, tiles_x, tiles_y, scale
};

class SignatureLayoutTest : public ::testing::TestWithParam<LayoutCase> {};

TEST_P(SignatureLayoutTest, FewestSquareTilesThenFourTimesAsManyDownToTwoPixels) {
  const LayoutCase& c = GetParam();
  const SignatureLayout& layout = LayoutFor(c.aspect);
  EXPECT_EQ(layout.width_px, c.width);
  EXPECT_EQ(layout.height_px, c.height);
  ASSERT_EQ(layout.levels.size(), c.levels.size());
  int first = 0;
  for (size_t l = 0; l < c.levels.size(); ++l) {
    const SignatureLevel& level = layout.levels[l];
    EXPECT_EQ(level.tile_px, c.levels[l][0]) << "level " << l;
    EXPECT_EQ(level.tiles_x, c.levels[l][1]) << "level " << l;
    EXPECT_EQ(level.tiles_y, c.levels[l][2]) << "level " << l;
    EXPECT_EQ(level.scale, c.levels[l][3]) << "level " << l;
    EXPECT_EQ(level.first_tile, first) << "level " << l;
    // The tiles cover the warped window exactly.
    EXPECT_EQ(level.tiles() * level.tile_px * level.tile_px, c.width * c.height);
    if (l > 0) {
      EXPECT_EQ(level.tiles(), 4 * layout.levels[l - 1].tiles());
    }
    first += level.tiles();
  }
  EXPECT_EQ(layout.total_tiles, first);
  EXPECT_EQ(layout.levels.back().tile_px, kMinTilePx);
}

std::string LayoutName(const ::testing::TestParamInfo<LayoutCase>& info) {
  return "w" + std::to_string(info.param.width) + "_h" + std::to_string(info.param.height);
}

INSTANTIATE_TEST_SUITE_P(
    AllFiveClasses, SignatureLayoutTest,
    ::testing::Values(
        LayoutCase{AspectClass::kSquare, 16, 16, {{16, 1, 1, 0}, {8, 2, 2, 1}, {4, 4, 4, 2}, {2, 8, 8, 3}}},
        // Thesis: "for an aspect ratio of 1/2 this equates to two 8x8 operations".
        LayoutCase{AspectClass::kHalf, 8, 16, {{8, 1, 2, 1}, {4, 2, 4, 2}, {2, 4, 8, 3}}},
        LayoutCase{AspectClass::kDouble, 16, 8, {{8, 2, 1, 1}, {4, 4, 2, 2}, {2, 8, 4, 3}}},
        LayoutCase{AspectClass::kQuarter, 4, 16, {{4, 1, 4, 2}, {2, 2, 8, 3}}},
        LayoutCase{AspectClass::kQuadruple, 16, 4, {{4, 4, 1, 2}, {2, 8, 2, 3}}}),
    LayoutName);

TEST(ClassifyAspect, NearestClassInLogRatio) {
  EXPECT_EQ(ClassifyAspect(10, 10), AspectClass::kSquare);
  EXPECT_EQ(ClassifyAspect(7, 5), AspectClass::kSquare);     // 1.40 < sqrt 2
  EXPECT_EQ(ClassifyAspect(10, 7), AspectClass::kDouble);    // 1.43 > sqrt 2
  EXPECT_EQ(ClassifyAspect(5, 7), AspectClass::kSquare);
  EXPECT_EQ(ClassifyAspect(7, 10), AspectClass::kHalf);
  EXPECT_EQ(ClassifyAspect(28, 10), AspectClass::kDouble);   // 2.8 < 2 sqrt 2
  EXPECT_EQ(ClassifyAspect(29, 10), AspectClass::kQuadruple);
  EXPECT_EQ(ClassifyAspect(10, 29), AspectClass::kQuarter);
  EXPECT_EQ(ClassifyAspect(100, 1), AspectClass::kQuadruple);
  EXPECT_EQ(ClassifyAspect(1, 100), AspectClass::kQuarter);
  EXPECT_THROW(ClassifyAspect(0, 5), std::invalid_argument);
}

TEST(AspectClass, NamesRoundTrip) {
  for (int c = 0; c < kNumAspectClasses; ++c) {
    const auto aspect = static_cast<AspectClass>(c);
    EXPECT_EQ(ParseAspectClass(AspectClassName(aspect)), aspect);
  }
  EXPECT_EQ(ParseAspectClass("3"), std::nullopt);
  EXPECT_DOUBLE_EQ(AspectRatio(AspectClass::kQuarter), 0.25);
  EXPECT_DOUBLE_EQ(AspectRatio(AspectClass::kQuadruple), 4.0);
}

// ---- Whole signatures ---------------------------------------------------

cv::Mat RandomImage(int width, int height, uint32_t seed, int lo = 0, int hi = 255) {
  cv::Mat image(height, width, CV_8UC3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(lo, hi);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width * 3; ++x) image.ptr<uint8_t>(y)[x] = static_cast<uint8_t>(value(rng));
  // Some structure so that the frequencies are not all alike.
  cv::circle(image, {width / 2, height / 2}, std::max(1, std::min(width, height) / 3), cv::Scalar(20, 200, 240),
             cv::FILLED);
  return image;
}

TEST(Signature, SizesFollowTheLayout) {
  SignatureWorkspace ws;
  Signature s;
  for (const SignaturePlanes planes : {SignaturePlanes::kBgr, SignaturePlanes::kGray})
    for (const bool chroma : {true, false}) {
      SignatureOptions options;
      options.planes = planes;
      options.chromaticity = chroma;
      const cv::Mat image = RandomImage(40, 40, 3);
      ComputeSignature(image, cv::Rect(2, 3, 30, 9), options, ws, s);  // 30 x 9: class 4
      EXPECT_EQ(s.aspect, AspectClass::kQuadruple);
      EXPECT_EQ(s.values.size(), static_cast<size_t>(20 * ValuesPerTile(planes, chroma)));
      EXPECT_EQ(s.coverage.size(), 20u);
      for (float v : s.values) {
        EXPECT_GE(v, 0.0f);
        EXPECT_LE(v, 1.0f);
      }
    }
}

// The FFT kernels (float, four planes per vector) against the definition
// (double, direct DFT), on random windows of every class and awkward sizes
// (enlarged, shrunk, 1-pixel, odd).
TEST(Signature, FastPathMatchesTheReferenceDft) {
  std::mt19937 rng(11);
  SignatureWorkspace ws;
  Signature fast;
  const cv::Mat image = RandomImage(97, 83, 5);
  const std::vector<cv::Rect> boxes = {{0, 0, 97, 83}, {5, 5, 16, 16}, {3, 7, 1, 1},  {10, 2, 2, 3},
                                       {1, 1, 33, 8},  {4, 9, 7, 29},  {0, 0, 90, 21}, {20, 30, 5, 17},
                                       {6, 6, 13, 13}, {40, 1, 50, 50}};
  for (const SignaturePlanes planes : {SignaturePlanes::kBgr, SignaturePlanes::kGray}) {
    SignatureOptions options;
    options.planes = planes;
    for (const cv::Rect& box : boxes) {
      ComputeSignature(image, box, options, ws, fast);
      const Signature reference = ComputeSignatureReference(image, cv::Mat(), box, options);
      ASSERT_EQ(fast.aspect, reference.aspect);
      ASSERT_EQ(fast.values.size(), reference.values.size());
      double worst = 0.0;
      for (size_t i = 0; i < fast.values.size(); ++i)
        worst = std::max(worst, std::abs(static_cast<double>(fast.values[i]) - reference.values[i]));
      EXPECT_LT(worst, 2e-5) << SignaturePlanesName(planes) << " box " << box;
      // The fast path sums coverage up the tile tree (TileLaneSums), the
      // reference per tile: the same to float rounding.
      ASSERT_EQ(fast.coverage.size(), reference.coverage.size());
      for (size_t i = 0; i < fast.coverage.size(); ++i)
        EXPECT_NEAR(fast.coverage[i], reference.coverage[i], 1e-6) << "tile " << i << " box " << box;
    }
  }
}

// F and chromaticity are ratios: scaling every channel by the same gain
// (illumination) leaves the signature unchanged. Values are even so that
// halving them is exact in 8 bits.
TEST(Signature, InvariantToIlluminationScaling) {
  cv::Mat image = cv::min(RandomImage(30, 24, 9, 0, 127), 127);
  image *= 2;  // even values 0..254
  const cv::Mat dim = image / 2;
  SignatureWorkspace ws;
  Signature bright, dark;
  for (const SignaturePlanes planes : {SignaturePlanes::kBgr, SignaturePlanes::kGray}) {
    SignatureOptions options;
    options.planes = planes;
    for (const cv::Rect& box : {cv::Rect(0, 0, 30, 24), cv::Rect(3, 2, 5, 6), cv::Rect(1, 1, 27, 7)}) {
      ComputeSignature(image, box, options, ws, bright);
      ComputeSignature(dim, box, options, ws, dark);
      ASSERT_EQ(bright.values.size(), dark.values.size());
      for (size_t i = 0; i < bright.values.size(); ++i)
        EXPECT_NEAR(bright.values[i], dark.values[i], 1e-5) << "value " << i << " box " << box;
    }
  }
}

// A flat window has F = 0 everywhere and its colour's chromaticity.
TEST(Signature, FlatWindowHasZeroFrequencyAndItsChromaticity) {
  const cv::Mat image(20, 20, CV_8UC3, cv::Scalar(50, 100, 150));  // B, G, R
  SignatureWorkspace ws;
  Signature s;
  ComputeSignature(image, cv::Rect(0, 0, 20, 20), SignatureOptions{}, ws, s);
  const int per_tile = ValuesPerTile(SignaturePlanes::kBgr, true);
  for (int t = 0; t < LayoutFor(AspectClass::kSquare).total_tiles; ++t) {
    for (int p = 0; p < 3; ++p) EXPECT_NEAR(s.values[t * per_tile + p], 0.0f, 1e-6) << t;
    EXPECT_NEAR(s.values[t * per_tile + 3], 50.0 / 300.0, 1e-6);
    EXPECT_NEAR(s.values[t * per_tile + 4], 150.0 / 300.0, 1e-6);
  }
}

// A circular shift leaves DFT magnitudes, hence F, unchanged: the 16x16
// level does not see where the content of its one tile sits -- that is the
// phase the finer levels' tile layout carries. (Exact integer pixels: F
// weighs every coefficient's magnitude linearly, so even 1-level rounding
// differences between two renderings would move it.)
TEST(Signature, CoarsestLevelIgnoresACircularShift) {
  const cv::Mat a = RandomImage(16, 16, 21);
  cv::Mat b(16, 16, CV_8UC3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) b.at<cv::Vec3b>(y, x) = a.at<cv::Vec3b>((y + 3) % 16, (x + 5) % 16);
  SignatureWorkspace ws;
  Signature sa, sb;
  SignatureOptions options;
  options.chromaticity = false;
  ComputeSignature(a, cv::Rect(0, 0, 16, 16), options, ws, sa);
  ComputeSignature(b, cv::Rect(0, 0, 16, 16), options, ws, sb);
  for (int p = 0; p < 3; ++p) EXPECT_NEAR(sa.values[p], sb.values[p], 1e-5) << p;
  // ... while the finer levels do see it (their tiles' content moved).
  double diff = 0.0;
  for (size_t i = 3; i < sa.values.size(); ++i) diff += std::abs(sa.values[i] - sb.values[i]);
  EXPECT_GT(diff, 0.5);
}

TEST(Signature, CoverageIsTheMeanMaskPerTile) {
  const cv::Mat image = RandomImage(16, 16, 2);
  cv::Mat mask(16, 16, CV_8UC1, cv::Scalar(0));
  mask(cv::Rect(0, 0, 8, 16)).setTo(255);  // the left half
  SignatureWorkspace ws;
  Signature s;
  ComputeSignature(image, mask, cv::Rect(0, 0, 16, 16), SignatureOptions{}, ws, s);
  EXPECT_NEAR(s.coverage[0], 0.5f, 1e-6);  // the 16x16 tile
  EXPECT_NEAR(s.coverage[1], 1.0f, 1e-6);  // 8x8 top-left
  EXPECT_NEAR(s.coverage[2], 0.0f, 1e-6);  // 8x8 top-right
  ComputeSignature(image, cv::Rect(0, 0, 16, 16), SignatureOptions{}, ws, s);
  for (float c : s.coverage) EXPECT_FLOAT_EQ(c, 1.0f);
}

TEST(Signature, RejectsBadInputsNamingTheProblem) {
  SignatureWorkspace ws;
  Signature s;
  const cv::Mat image = RandomImage(10, 10, 1);
  EXPECT_THAT([&] { ComputeSignature(image, cv::Rect(5, 5, 6, 2), SignatureOptions{}, ws, s); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("not inside")));
  EXPECT_THROW(ComputeSignature(image, cv::Rect(0, 0, 0, 3), SignatureOptions{}, ws, s), std::invalid_argument);
  cv::Mat gray(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THAT([&] { ComputeSignature(gray, cv::Rect(0, 0, 4, 4), SignatureOptions{}, ws, s); },
              ::testing::ThrowsMessage<std::invalid_argument>(::testing::HasSubstr("CV_8UC3")));
  cv::Mat small_mask(5, 5, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(ComputeSignature(image, small_mask, cv::Rect(0, 0, 4, 4), SignatureOptions{}, ws, s),
               std::invalid_argument);
}

}  // namespace
}  // namespace raven::recognition
