#include "raven/features/contrast_features.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <ostream>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "feature_test_images.h"
#include "raven/core/supplementary_gray.h"

namespace raven {
namespace {

using test::ImageKind;

constexpr std::array<ContrastScheme, 4> kAllSchemes = {
    ContrastScheme::kFullContrast, ContrastScheme::kColourContrast, ContrastScheme::kHalfContrast,
    ContrastScheme::kBlurredHalfContrast};

// (x, y, class) of every feature, in the FeatureSet's order.
using Feature = std::tuple<int, int, int>;
std::vector<Feature> Features(const FeatureSet& set) {
  std::vector<Feature> features;
  for (const cv::Point& p : set.points) features.emplace_back(p.x, p.y, set.classes.at<uint8_t>(p.y, p.x));
  return features;
}

ContrastOptions WithScheme(ContrastScheme scheme) {
  ContrastOptions options;
  options.scheme = scheme;
  return options;
}

std::vector<Feature> Extract(const cv::Mat& bgr, const ContrastOptions& options) {
  FeatureSet out;
  ContrastWorkspace ws;
  ExtractContrastFeatures(bgr, options, out, ws);
  return Features(out);
}
std::vector<Feature> Extract(const cv::Mat& bgr, ContrastScheme scheme) {
  return Extract(bgr, WithScheme(scheme));
}

// The invariants every FeatureSet must satisfy: points row-major and
// exactly the pixels whose class is not kNoFeature; every class valid; the
// border never a feature; the result's count and histogram agree.
::testing::AssertionResult IsConsistent(const FeatureSet& set, const ContrastResult& result,
                                        bool histogram) {
  const cv::Mat& classes = set.classes;
  size_t next = 0;
  std::array<int, kNumContrastClasses> counts{};
  for (int y = 0; y < classes.rows; ++y)
    for (int x = 0; x < classes.cols; ++x) {
      const int c = classes.at<uint8_t>(y, x);
      if (c == kNoFeature) continue;
      if (x == 0 || y == 0 || x == classes.cols - 1 || y == classes.rows - 1)
        return ::testing::AssertionFailure() << "border feature at " << x << "," << y;
      if (!IsValidContrastClass(c))
        return ::testing::AssertionFailure() << "dropped class " << c << " at " << x << "," << y;
      if (next >= set.points.size() || set.points[next] != cv::Point(x, y))
        return ::testing::AssertionFailure() << "points not the features in row-major order at " << x
                                             << "," << y;
      ++next;
      ++counts[c];
    }
  if (next != set.points.size())
    return ::testing::AssertionFailure() << set.points.size() - next << " points without a class";
  if (result.feature_count != static_cast<int>(set.points.size()))
    return ::testing::AssertionFailure() << "feature_count " << result.feature_count;
  for (int c = 0; c < kNumContrastClasses; ++c)
    if (result.class_histogram[c] != (histogram ? counts[c] : 0))
      return ::testing::AssertionFailure() << "histogram of class " << c << " is "
                                           << result.class_histogram[c];
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult SameFeatures(const FeatureSet& a, const FeatureSet& b) {
  if (a.classes.size() != b.classes.size() || a.classes.type() != b.classes.type())
    return ::testing::AssertionFailure() << "class maps differ in size or type";
  if (!a.classes.empty() && cv::norm(a.classes, b.classes, cv::NORM_INF) != 0.0) {
    for (int y = 0; y < a.classes.rows; ++y)
      for (int x = 0; x < a.classes.cols; ++x)
        if (a.classes.at<uint8_t>(y, x) != b.classes.at<uint8_t>(y, x))
          return ::testing::AssertionFailure()
                 << "class at (" << x << ", " << y << "): " << int{a.classes.at<uint8_t>(y, x)}
                 << " vs " << int{b.classes.at<uint8_t>(y, x)};
  }
  if (a.points != b.points) return ::testing::AssertionFailure() << "point lists differ";
  return ::testing::AssertionSuccess();
}

// ---- Hand-made patterns with classes worked out on paper ----

TEST(ContrastFeaturesTest, BrightDotOnFlatGray) {
  cv::Mat image = test::GrayPattern({5, 5}, 100);
  test::SetGray(image, 2, 2, 200);
  // The dot is darker-all-round (class 0); its left neighbour sees a
  // lighter right (27 + 9 + 3 + 2 = 41), its right one a lighter left (43);
  // above and below it the contrast is horizontal only (49, 67): dropped.
  const std::vector<Feature> full = {{1, 2, 41}, {2, 2, 0}, {3, 2, 43}};
  EXPECT_EQ(Extract(image, ContrastScheme::kFullContrast), full);
  // Gray pixels of different brightness: the colour classifier agrees.
  EXPECT_EQ(Extract(image, ContrastScheme::kColourContrast), full);
  // Half contrast: only pixels whose right neighbour differs.
  const std::vector<Feature> half = {{1, 2, 41}, {2, 2, 0}};
  EXPECT_EQ(Extract(image, ContrastScheme::kHalfContrast), half);
  // Blurred [1 2 1] / 4, row 2 becomes 100 125 150 125 100: every step
  // exceeds T = 8. (1,2): t, b, l darker, r lighter -> 2; (2,2): all
  // darker -> 0; (3,2): t, b darker, l lighter, r darker -> 6.
  const std::vector<Feature> blurred = {{1, 2, 2}, {2, 2, 0}, {3, 2, 6}};
  EXPECT_EQ(Extract(image, ContrastScheme::kBlurredHalfContrast), blurred);
}

TEST(ContrastFeaturesTest, MixedNeighbourhood) {
  cv::Mat image = test::GrayPattern({5, 5}, 100);
  test::SetGray(image, 2, 1, 50);   // above the centre: darker
  test::SetGray(image, 2, 3, 150);  // below: lighter
  test::SetGray(image, 3, 2, 200);  // right: lighter
  // Centre (2,2): top 0, bottom 2, left 1, right 2 -> 0 + 18 + 3 + 2 = 23.
  const std::vector<Feature> full = {
      {1, 1, 39}, {2, 1, 80}, {3, 1, 46},  // (3,1): t 1, b 2, l 0, r 1
      {2, 2, 23}, {3, 2, 0},               // (1,2) is homogeneous
      {1, 3, 41}, {2, 3, 0}, {3, 3, 70}};  // (3,3): t 2, b 1, l 2, r 1
  EXPECT_EQ(Extract(image, ContrastScheme::kFullContrast), full);
  EXPECT_EQ(Extract(image, ContrastScheme::kColourContrast), full);
  const std::vector<Feature> half = {{1, 1, 39}, {2, 1, 80}, {2, 2, 23},
                                     {3, 2, 0},  {1, 3, 41}, {2, 3, 0}};
  EXPECT_EQ(Extract(image, ContrastScheme::kHalfContrast), half);
  // A threshold above every step: nothing.
  ContrastOptions high = WithScheme(ContrastScheme::kFullContrast);
  high.contrast_threshold = 100;
  EXPECT_EQ(Extract(image, high), std::vector<Feature>{});
}

TEST(ContrastFeaturesTest, SaturatedDotOfEqualIntensityIsOnlyAColourContrast) {
  cv::Mat image = test::GrayPattern({5, 5}, 100);
  image.at<cv::Vec3b>(2, 2) = cv::Vec3b(50, 50, 200);  // red, mean 100 like the gray
  // Gray-level schemes see a flat image.
  for (ContrastScheme s : {ContrastScheme::kFullContrast, ContrastScheme::kHalfContrast,
                           ContrastScheme::kBlurredHalfContrast})
    EXPECT_EQ(Extract(image, s), std::vector<Feature>{}) << ContrastSchemeName(s);
  // Colour: the red centre's gray neighbours are duller (digit 0 all round);
  // its gray left neighbour's right neighbour is more colourful (digit 2).
  const std::vector<Feature> colour = {{1, 2, 41}, {2, 2, 0}, {3, 2, 43}};
  EXPECT_EQ(Extract(image, ContrastScheme::kColourContrast), colour);
}

TEST(ContrastFeaturesTest, TwoColoursOfEqualIntensityAreAContrastForColourOnly) {
  // Red | green, both B + G + R = 300: the supplementary gray is flat 100.
  cv::Mat image(6, 10, CV_8UC3, cv::Scalar(50, 50, 200));
  image.colRange(5, 10).setTo(cv::Scalar(50, 200, 50));
  EXPECT_EQ(Extract(image, ContrastScheme::kFullContrast), std::vector<Feature>{});
  // Equally dull (both 71) and equally bright: "lighter or equal" -> 2 on
  // both sides of the boundary, in every interior row.
  std::vector<Feature> expected;
  for (int y = 1; y < 5; ++y) {
    expected.emplace_back(4, y, 41);
    expected.emplace_back(5, y, 43);
  }
  EXPECT_EQ(Extract(image, ContrastScheme::kColourContrast), expected);
}

TEST(ContrastFeaturesTest, GrayNextToSaturatedGivesTheDullnessDigit) {
  // Gray 128 | saturated blue (255, 0, 0), sum 255 < 384: by intensity the
  // blue is darker, but dullness decides first.
  cv::Mat image(5, 8, CV_8UC3, cv::Scalar(128, 128, 128));
  image.colRange(4, 8).setTo(cv::Scalar(255, 0, 0));
  const std::vector<Feature> colour = Extract(image, ContrastScheme::kColourContrast);
  ASSERT_EQ(colour.size(), 6u);
  for (const auto& [x, y, c] : colour) {
    const ContrastDigits d = DigitsOfContrastClass(c);
    if (x == 3) {
      EXPECT_EQ(d.right, kDigitLighter) << "gray pixel: its right neighbour is more colourful";
    }
    if (x == 4) {
      EXPECT_EQ(d.left, kDigitDarker) << "blue pixel: its left neighbour is duller";
    }
    EXPECT_TRUE(x == 3 || x == 4);
  }
  // The gray classifier calls the blue darker (mean 85 < 128).
  const std::vector<Feature> full = Extract(image, ContrastScheme::kFullContrast);
  ASSERT_EQ(full.size(), 6u);
  EXPECT_EQ(DigitsOfContrastClass(std::get<2>(full[0])).right, kDigitDarker);
}

// ---- Properties ----

TEST(ContrastFeaturesTest, DroppedClassesNeverAppear) {
  for (ImageKind kind : {ImageKind::kRandom, ImageKind::kSmooth, ImageKind::kRealistic})
    for (ContrastScheme scheme : kAllSchemes) {
      ContrastOptions options = WithScheme(scheme);
      options.compute_class_histogram = true;
      options.contrast_threshold = 3;
      FeatureSet out;
      ContrastWorkspace ws;
      const ContrastResult result = ExtractContrastFeatures(test::MakeImage(kind, {97, 61}, 5), options, out, ws);
      EXPECT_TRUE(IsConsistent(out, result, true)) << ContrastSchemeName(scheme) << " " << test::ImageKindName(kind);
      EXPECT_GT(result.feature_count, 0);
      EXPECT_EQ(result.classified_pixels, 95 * 59);
      for (int c = 0; c < kNumContrastClasses; ++c)
        if (!IsValidContrastClass(c)) {
          EXPECT_EQ(result.class_histogram[c], 0) << c;
        }
    }
}

TEST(ContrastFeaturesTest, HalfContrastKeepsOnePointPerIsolatedVerticalEdgeCrossing) {
  // Three vertical steps, each isolated (flat for several columns around).
  cv::Mat image = test::GrayPattern({60, 12}, 40);
  image.colRange(15, 60).setTo(cv::Scalar::all(140));
  image.colRange(30, 60).setTo(cv::Scalar::all(90));
  image.colRange(45, 60).setTo(cv::Scalar::all(200));
  const std::vector<Feature> full = Extract(image, ContrastScheme::kFullContrast);
  const std::vector<Feature> half = Extract(image, ContrastScheme::kHalfContrast);
  EXPECT_EQ(full.size(), 10u * 3 * 2);  // both members of each pair, 10 interior rows
  ASSERT_EQ(half.size(), 10u * 3);      // one per row and crossing
  for (const auto& [x, y, c] : half) {
    EXPECT_TRUE(x == 14 || x == 29 || x == 44) << x;  // the left member of each pair
    EXPECT_NE(DigitsOfContrastClass(c).right, kDigitSame);
  }
}

TEST(ContrastFeaturesTest, HalfContrastIsTheLeftHalfOfFullContrastOnRealisticImages) {
  const cv::Mat image = test::RealisticImage({320, 240}, 21);
  const std::vector<Feature> full = Extract(image, ContrastScheme::kFullContrast);
  const std::vector<Feature> half = Extract(image, ContrastScheme::kHalfContrast);
  const std::set<Feature> full_set(full.begin(), full.end());
  std::set<std::pair<int, int>> half_points;
  for (const Feature& f : half) {
    // Same pixel, same class as in (a), right digit not "same".
    EXPECT_TRUE(full_set.count(f)) << std::get<0>(f) << "," << std::get<1>(f);
    EXPECT_NE(DigitsOfContrastClass(std::get<2>(f)).right, kDigitSame);
    half_points.insert({std::get<0>(f), std::get<1>(f)});
  }
  // Every dropped point of (a) is the right member of a pair whose left
  // member (x - 1) was kept: contrast is mutual on gray levels.
  for (const auto& [x, y, c] : full)
    if (!half_points.count({x, y}) && x >= 2) {
      EXPECT_TRUE(half_points.count({x - 1, y})) << x << "," << y;
    }
  // "Only half as many feature points" (4.3.1): exactly 1/2 for isolated
  // edges (the test above), more where contrasting pixels form runs (a run
  // of n contrasting pairs keeps n of n + 1 pixels), as in texture. The simulator's
  // "raven" frames measure 0.69.
  const double ratio = static_cast<double>(half.size()) / static_cast<double>(full.size());
  std::printf("half / full = %zu / %zu = %.3f\n", half.size(), full.size(), ratio);
  EXPECT_GE(ratio, 0.5);
  EXPECT_LE(ratio, 0.75);
}

TEST(ContrastFeaturesTest, BlurSuppressesFineStripesButKeepsAWideStep) {
  // Left: period-2 stripes of 60/160 (fine texture). Right: flat 40 then a
  // wide step to 200 at column 50.
  cv::Mat image = test::GrayPattern({70, 10}, 40);
  for (int x = 0; x < 30; ++x) image.col(x).setTo(cv::Scalar::all(x % 2 == 0 ? 60 : 160));
  image.colRange(50, 70).setTo(cv::Scalar::all(200));
  const auto count_in = [](const std::vector<Feature>& f, int x0, int x1) {
    return std::count_if(f.begin(), f.end(), [&](const Feature& g) {
      return std::get<0>(g) >= x0 && std::get<0>(g) < x1;
    });
  };
  const std::vector<Feature> half = Extract(image, ContrastScheme::kHalfContrast);
  const std::vector<Feature> blurred = Extract(image, ContrastScheme::kBlurredHalfContrast);
  EXPECT_EQ(count_in(half, 1, 28), 27 * 8);  // every stripe pixel
  EXPECT_EQ(count_in(blurred, 2, 28), 0);    // the blurred stripes are flat
  // The step: at least one point per interior row within a pixel of it.
  for (int y = 1; y < 9; ++y) {
    const bool found = std::any_of(blurred.begin(), blurred.end(), [&](const Feature& f) {
      return std::get<1>(f) == y && std::get<0>(f) >= 48 && std::get<0>(f) <= 50;
    });
    EXPECT_TRUE(found) << "row " << y;
  }
  EXPECT_EQ(count_in(half, 49, 50), 8);  // unblurred: exactly the left member
}

TEST(ContrastFeaturesTest, BlurReducesTreeTextureFeaturesOnRealisticImages) {
  const cv::Size size(320, 240);
  const cv::Mat image = test::RealisticImage(size, 4);
  const auto in_trees = [&](const std::vector<Feature>& features) {
    long n = 0;
    for (const auto& [x, y, c] : features)
      for (const cv::Rect& tree : test::RealisticTreeRegions(size))
        if (tree.contains({x, y})) ++n;
    return n;
  };
  const long half = in_trees(Extract(image, ContrastScheme::kHalfContrast));
  const long blurred = in_trees(Extract(image, ContrastScheme::kBlurredHalfContrast));
  std::printf("tree features: half %ld, blurred half %ld\n", half, blurred);
  EXPECT_LT(blurred, half);
}

TEST(ContrastFeaturesTest, TinyImagesHaveNoFeatures) {
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(2, 2), cv::Size(2, 9), cv::Size(9, 2)})
    for (ContrastScheme scheme : kAllSchemes) {
      FeatureSet out;
      ContrastWorkspace ws;
      const ContrastResult r = ExtractContrastFeatures(test::RandomImage(size, 1), WithScheme(scheme), out, ws);
      EXPECT_EQ(r.feature_count, 0);
      EXPECT_EQ(r.classified_pixels, 0);
      EXPECT_EQ(out.classes.size(), size);
      EXPECT_EQ(cv::countNonZero(out.classes != kNoFeature), 0);
    }
}

// ---- Fast == reference, bit for bit ----

struct ExactnessCase {
  ContrastScheme scheme;
  cv::Size size;
  ImageKind kind;
};

void PrintTo(const ExactnessCase& c, std::ostream* os) {
  *os << ContrastSchemeName(c.scheme) << " " << c.size.width << "x" << c.size.height << " "
      << test::ImageKindName(c.kind);
}

std::string CaseName(const ::testing::TestParamInfo<ExactnessCase>& info) {
  std::string scheme = ContrastSchemeName(info.param.scheme);
  scheme.erase(std::remove(scheme.begin(), scheme.end(), '-'), scheme.end());
  return scheme + "_" + std::to_string(info.param.size.width) + "x" +
         std::to_string(info.param.size.height) + "_" + test::ImageKindName(info.param.kind);
}

std::vector<ExactnessCase> ExactnessCases() {
  std::vector<ExactnessCase> cases;
  const std::vector<cv::Size> sizes = {{1, 1}, {2, 2}, {3, 7}, {7, 3}, {18, 4}, {33, 5}, {161, 121}};
  for (ContrastScheme scheme : kAllSchemes) {
    for (const cv::Size& size : sizes)
      for (ImageKind kind : {ImageKind::kRandom, ImageKind::kSmooth, ImageKind::kRealistic})
        cases.push_back({scheme, size, kind});
    for (ImageKind kind : {ImageKind::kRandom, ImageKind::kSmooth}) cases.push_back({scheme, {1280, 720}, kind});
  }
  return cases;
}

class ContrastExactnessTest : public ::testing::TestWithParam<ExactnessCase> {};

TEST_P(ContrastExactnessTest, FastEqualsReference) {
  const ExactnessCase& c = GetParam();
  const cv::Mat image = test::MakeImage(c.kind, c.size, 1000u + static_cast<uint64_t>(c.size.area()));
  ContrastOptions options = WithScheme(c.scheme);
  options.compute_class_histogram = true;
  FeatureSet reference;
  const ContrastResult reference_result = ExtractContrastFeaturesReference(image, options, reference);
  // Both kernels: the AVX2 ones (where the CPU has them) and the portable ones.
  for (const bool avx2 : {true, false}) {
    SCOPED_TRACE(avx2 ? "AVX2 kernels" : "portable kernels");
    options.use_avx2 = avx2;
    FeatureSet fast;
    ContrastWorkspace ws;
    const ContrastResult fast_result = ExtractContrastFeatures(image, options, fast, ws);
    EXPECT_TRUE(SameFeatures(fast, reference));
    EXPECT_TRUE(IsConsistent(fast, fast_result, true));
    EXPECT_EQ(fast_result.class_histogram, reference_result.class_histogram);
    EXPECT_EQ(fast_result.classified_pixels, reference_result.classified_pixels);
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, ContrastExactnessTest, ::testing::ValuesIn(ExactnessCases()), CaseName);

struct OptionsCase {
  std::string name;
  ContrastOptions options;
};

void PrintTo(const OptionsCase& c, std::ostream* os) { *os << c.name; }

std::vector<OptionsCase> OptionsCases() {
  std::vector<OptionsCase> cases;
  for (int t : {0, 1, 2, 30, 254}) {
    for (ContrastScheme s : {ContrastScheme::kFullContrast, ContrastScheme::kHalfContrast,
                             ContrastScheme::kBlurredHalfContrast}) {
      ContrastOptions o = WithScheme(s);
      o.contrast_threshold = t;
      std::string name = ContrastSchemeName(s);
      name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
      cases.push_back({name + "_T" + std::to_string(t), o});
    }
  }
  for (int k = 1; k <= 9; k += 2) {
    ContrastOptions o = WithScheme(ContrastScheme::kBlurredHalfContrast);
    o.blur_width = k;
    o.contrast_threshold = 2;
    cases.push_back({"blurredhalf_k" + std::to_string(k), o});
  }
  const auto colour = [](int gray, double gray_like, double colour_like, int margin) {
    ContrastOptions o = WithScheme(ContrastScheme::kColourContrast);
    o.gray_dullness_threshold = gray;
    o.gray_likeness_threshold = gray_like;
    o.colour_likeness_threshold = colour_like;
    o.dullness_margin = margin;
    return o;
  };
  cases.push_back({"colour_AllZero", colour(0, 0.0, 0.0, 0)});
  cases.push_back({"colour_AllGray", colour(255, 5.5, 100.0, 3)});
  cases.push_back({"colour_Tight", colour(4, 3.0, 4.3, 1)});
  cases.push_back({"colour_Loose", colour(30, 60.0, 90.0, 40)});
  cases.push_back({"colour_AllAlike", colour(10, 442.0, 442.0, 6)});
  return cases;
}

class ContrastOptionsExactnessTest : public ::testing::TestWithParam<OptionsCase> {};

TEST_P(ContrastOptionsExactnessTest, FastEqualsReference) {
  for (ImageKind kind : {ImageKind::kRandom, ImageKind::kSmooth, ImageKind::kRealistic}) {
    const cv::Mat image = test::MakeImage(kind, {161, 121}, 77);
    FeatureSet reference;
    ExtractContrastFeaturesReference(image, GetParam().options, reference);
    for (const bool avx2 : {true, false}) {
      ContrastOptions options = GetParam().options;
      options.use_avx2 = avx2;
      FeatureSet fast;
      ContrastWorkspace ws;
      ExtractContrastFeatures(image, options, fast, ws);
      EXPECT_TRUE(SameFeatures(fast, reference)) << test::ImageKindName(kind) << (avx2 ? " AVX2" : " portable");
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Options, ContrastOptionsExactnessTest, ::testing::ValuesIn(OptionsCases()),
                         [](const ::testing::TestParamInfo<OptionsCase>& info) { return info.param.name; });

TEST(ContrastFeaturesTest, ViewsIntoLargerImagesGiveTheSameResult) {
  const cv::Mat big = test::RealisticImage({200, 150}, 8);
  const cv::Rect roi(7, 5, 131, 97);
  const cv::Mat view = big(roi), copy = big(roi).clone();
  ASSERT_FALSE(view.isContinuous());
  for (ContrastScheme scheme : kAllSchemes) {
    FeatureSet from_view, from_copy, reference;
    ContrastWorkspace ws;
    ExtractContrastFeatures(view, WithScheme(scheme), from_view, ws);
    ExtractContrastFeatures(copy, WithScheme(scheme), from_copy, ws);
    ExtractContrastFeaturesReference(view, WithScheme(scheme), reference);
    EXPECT_TRUE(SameFeatures(from_view, from_copy)) << ContrastSchemeName(scheme);
    EXPECT_TRUE(SameFeatures(from_view, reference)) << ContrastSchemeName(scheme);
  }
}

TEST(ContrastFeaturesTest, FromGrayEqualsTheColourImagePath) {
  const cv::Mat image = test::RealisticImage({161, 121}, 12);
  cv::Mat gray;
  SupplementaryGray(image, gray);
  for (ContrastScheme scheme : {ContrastScheme::kFullContrast, ContrastScheme::kHalfContrast,
                                ContrastScheme::kBlurredHalfContrast}) {
    FeatureSet from_bgr, from_gray;
    ContrastWorkspace ws1, ws2;
    ExtractContrastFeatures(image, WithScheme(scheme), from_bgr, ws1);
    ExtractContrastFeaturesFromGray(gray, WithScheme(scheme), from_gray, ws2);
    EXPECT_TRUE(SameFeatures(from_bgr, from_gray)) << ContrastSchemeName(scheme);
  }
}

// ---- Buffers and errors ----

TEST(ContrastFeaturesTest, ReusesBuffersAcrossCallsOfTheSameSize) {
  for (ContrastScheme scheme : kAllSchemes) {
    const cv::Mat a = test::RealisticImage({160, 120}, 1), b = test::RealisticImage({160, 120}, 2);
    FeatureSet out;
    ContrastWorkspace ws;
    ExtractContrastFeatures(a, WithScheme(scheme), out, ws);
    const uint8_t* classes = out.classes.data;
    const cv::Point* points = out.points.data();
    const uint8_t* ring = ws.ring.data();
    const uint8_t* gray_row = ws.gray_row.data();
    const uint16_t* sum_ring = ws.sum_ring.data();
    const uint8_t* dullness_ring = ws.dullness_ring.data();
    ExtractContrastFeatures(b, WithScheme(scheme), out, ws);
    EXPECT_EQ(out.classes.data, classes) << ContrastSchemeName(scheme);
    EXPECT_EQ(out.points.data(), points) << ContrastSchemeName(scheme);
    EXPECT_EQ(ws.ring.data(), ring);
    EXPECT_EQ(ws.gray_row.data(), gray_row);
    EXPECT_EQ(ws.sum_ring.data(), sum_ring);
    EXPECT_EQ(ws.dullness_ring.data(), dullness_ring);
    // The second call's output is b's, not a mix.
    FeatureSet reference;
    ExtractContrastFeaturesReference(b, WithScheme(scheme), reference);
    EXPECT_TRUE(SameFeatures(out, reference)) << ContrastSchemeName(scheme);
    // A new size: still correct.
    const cv::Mat c = test::RandomImage({37, 23}, 3);
    ExtractContrastFeatures(c, WithScheme(scheme), out, ws);
    ExtractContrastFeaturesReference(c, WithScheme(scheme), reference);
    EXPECT_TRUE(SameFeatures(out, reference)) << ContrastSchemeName(scheme);
  }
}

TEST(ContrastFeaturesTest, RejectsWrongImages) {
  FeatureSet out;
  ContrastWorkspace ws;
  const ContrastOptions options;
  EXPECT_THROW(ExtractContrastFeatures(cv::Mat(), options, out, ws), std::invalid_argument);
  EXPECT_THROW(ExtractContrastFeatures(cv::Mat(8, 8, CV_8UC1), options, out, ws), std::invalid_argument);
  EXPECT_THROW(ExtractContrastFeatures(cv::Mat(8, 8, CV_16UC3), options, out, ws), std::invalid_argument);
  EXPECT_THROW(ExtractContrastFeaturesReference(cv::Mat(8, 8, CV_8UC4), options, out), std::invalid_argument);
  EXPECT_THROW(ExtractContrastFeaturesFromGray(cv::Mat(8, 8, CV_8UC3), options, out, ws),
               std::invalid_argument);
  EXPECT_THROW(ExtractContrastFeaturesFromGray(cv::Mat(), options, out, ws), std::invalid_argument);
  EXPECT_THROW(ExtractContrastFeaturesFromGray(cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)),
                                               WithScheme(ContrastScheme::kColourContrast), out, ws),
               std::invalid_argument);
  // The output map as the input.
  FeatureSet self;
  self.classes = cv::Mat(8, 8, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(ExtractContrastFeaturesFromGray(self.classes, options, self, ws), std::invalid_argument);
  try {
    ExtractContrastFeatures(cv::Mat(8, 8, CV_8UC1), options, out, ws);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CV_8UC3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace raven
