#include "raven/features/colour_classifier.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace raven {
namespace {

TEST(ColourClassifierTest, IntegerSqrtIsExactOverTheWholeRangeUsed) {
  for (int v = 0; v <= kMaxIntegerSqrtArgument; ++v) {
    const int s = IntegerSqrt(v);
    ASSERT_LE(s * s, v) << v;
    ASSERT_GT((s + 1) * (s + 1), v) << v;
  }
}

TEST(ColourClassifierTest, DullnessIsTheRoundedChannelDeviation) {
  EXPECT_EQ(PixelDullness(100, 100, 100), 0);
  EXPECT_EQ(PixelDullness(0, 0, 255), 120);    // sqrt(14450) = 120.2
  EXPECT_EQ(PixelDullness(0, 255, 255), 120);
  EXPECT_EQ(PixelDullness(90, 100, 110), 8);   // sqrt(200 / 3) = 8.16
  EXPECT_EQ(ChannelSpreadTimes9(0, 0, 255), 130050);
  cv::RNG rng(17);
  for (int i = 0; i < 200000; ++i) {
    const int b = rng.uniform(0, 256), g = rng.uniform(0, 256), r = rng.uniform(0, 256);
    const double mean = (b + g + r) / 3.0;
    const double variance = ((b - mean) * (b - mean) + (g - mean) * (g - mean) + (r - mean) * (r - mean)) / 3.0;
    ASSERT_EQ(PixelDullness(b, g, r), static_cast<int>(std::lround(std::sqrt(variance))))
        << b << " " << g << " " << r;
  }
}

TEST(ColourClassifierTest, ColourDistanceIsEquation3_1Squared) {
  EXPECT_EQ(ColourDistanceSquared(1, 2, 3, 4, 6, 15), 9 + 16 + 144);
  EXPECT_EQ(ColourDistanceSquared(0, 0, 0, 255, 255, 255), 195075);
}

TEST(ColourClassifierTest, LimitsAreTheFlooredSquares) {
  ContrastOptions options;
  options.gray_likeness_threshold = 16.0;
  options.colour_likeness_threshold = 24.5;
  const ColourClassifierLimits limits = ColourClassifierLimits::FromOptions(options);
  EXPECT_EQ(limits.gray_likeness_squared, 256);
  EXPECT_EQ(limits.colour_likeness_squared, 600);  // 600.25
  EXPECT_EQ(limits.gray_dullness, options.gray_dullness_threshold);
  EXPECT_EQ(limits.dullness_margin, options.dullness_margin);
}

class ColourDigitTest : public ::testing::Test {
 protected:
  int Digit(cv::Vec3b centre, cv::Vec3b neighbour) const {
    return ColourContrastDigit(centre[0] + centre[1] + centre[2], PixelDullness(centre[0], centre[1], centre[2]),
                               neighbour[0] + neighbour[1] + neighbour[2],
                               PixelDullness(neighbour[0], neighbour[1], neighbour[2]),
                               ColourDistanceSquared(centre[0], centre[1], centre[2], neighbour[0],
                                                     neighbour[1], neighbour[2]),
                               limits_);
  }
  ContrastOptions options_;
  ColourClassifierLimits limits_ = ColourClassifierLimits::FromOptions(options_);
};

TEST_F(ColourDigitTest, AlikeColoursAreTheSame) {
  EXPECT_EQ(Digit({100, 100, 100}, {100, 100, 100}), kDigitSame);
  EXPECT_EQ(Digit({100, 100, 100}, {108, 106, 104}), kDigitSame);  // distance 11.5 <= 16
  EXPECT_EQ(Digit({40, 40, 200}, {50, 50, 185}), kDigitSame);     // 20.6 <= 24 (colourful centre)
}

TEST_F(ColourDigitTest, TheLikenessThresholdHingesOnTheReferencesGrayness) {
  // The same distance (20.6) is "alike" for a colourful centre but not for a
  // gray one.
  EXPECT_EQ(Digit({40, 40, 200}, {50, 50, 185}), kDigitSame);
  EXPECT_NE(Digit({100, 100, 100}, {110, 110, 85}), kDigitSame);  // distance 20.6 > 16
}

TEST_F(ColourDigitTest, GrayVersusSaturatedGivesTheDullnessDigit) {
  // Equal intensity (sum 300), so only dullness can tell them apart.
  EXPECT_EQ(Digit({100, 100, 100}, {50, 50, 200}), kDigitLighter);  // neighbour more colourful
  EXPECT_EQ(Digit({50, 50, 200}, {100, 100, 100}), kDigitDarker);   // neighbour duller
  // Dullness wins over intensity: a darker but more colourful neighbour is 2.
  EXPECT_EQ(Digit({200, 200, 200}, {20, 20, 160}), kDigitLighter);
  EXPECT_EQ(Digit({20, 20, 160}, {200, 200, 200}), kDigitDarker);
}

TEST_F(ColourDigitTest, EquallyDullColoursFallBackToIntensity) {
  EXPECT_EQ(Digit({100, 100, 100}, {30, 30, 30}), kDigitDarker);
  EXPECT_EQ(Digit({100, 100, 100}, {180, 180, 180}), kDigitLighter);
  // Two hues, equally saturated: intensity decides.
  // (40, 40, 200) and (30, 190, 30) both have dullness 75; sums 280 and 250.
  EXPECT_EQ(Digit({40, 40, 200}, {30, 190, 30}), kDigitDarker);
  EXPECT_EQ(Digit({30, 190, 30}, {40, 40, 200}), kDigitLighter);
}

}  // namespace
}  // namespace raven
