#include "raven/features/contrast_options.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <gtest/gtest.h>

#include "raven/features/contrast_features.h"

namespace raven {
namespace {

::testing::AssertionResult FailsNaming(const ContrastOptions& options, const std::string& field) {
  const std::string error = options.Check();
  if (error.empty()) return ::testing::AssertionFailure() << "Check() accepted the options";
  if (error.find(field) == std::string::npos)
    return ::testing::AssertionFailure() << "Check() said \"" << error << "\", not naming " << field;
  return ::testing::AssertionSuccess();
}

TEST(ContrastOptionsTest, DefaultsAreValidAndTheThesisChoice) {
  const ContrastOptions options;
  EXPECT_EQ(options.Check(), "");
  EXPECT_EQ(options.scheme, ContrastScheme::kBlurredHalfContrast);
}

TEST(ContrastOptionsTest, CheckNamesTheBadField) {
  ContrastOptions o;
  o.contrast_threshold = -1;
  EXPECT_TRUE(FailsNaming(o, "contrast_threshold"));
  o = {};
  o.contrast_threshold = 255;
  EXPECT_TRUE(FailsNaming(o, "contrast_threshold"));
  o = {};
  o.blur_width = 4;
  EXPECT_TRUE(FailsNaming(o, "blur_width"));
  o.blur_width = 0;
  EXPECT_TRUE(FailsNaming(o, "blur_width"));
  o.blur_width = 11;
  EXPECT_TRUE(FailsNaming(o, "blur_width"));
  o = {};
  o.gray_dullness_threshold = -3;
  EXPECT_TRUE(FailsNaming(o, "gray_dullness_threshold"));
  o = {};
  o.gray_likeness_threshold = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(FailsNaming(o, "gray_likeness_threshold"));
  o = {};
  o.colour_likeness_threshold = -0.5;
  EXPECT_TRUE(FailsNaming(o, "colour_likeness_threshold"));
  o.colour_likeness_threshold = 1000.0;
  EXPECT_TRUE(FailsNaming(o, "colour_likeness_threshold"));
  o = {};
  o.dullness_margin = 256;
  EXPECT_TRUE(FailsNaming(o, "dullness_margin"));
  o = {};
  o.scheme = static_cast<ContrastScheme>(9);
  EXPECT_TRUE(FailsNaming(o, "scheme"));
}

TEST(ContrastOptionsTest, ExtractionThrowsWithTheFieldName) {
  ContrastOptions o;
  o.blur_width = 6;
  const cv::Mat bgr(8, 8, CV_8UC3, cv::Scalar::all(0));
  FeatureSet out;
  ContrastWorkspace ws;
  try {
    ExtractContrastFeatures(bgr, o, out, ws);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("blur_width"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ExtractContrastFeaturesReference(bgr, o, out), std::invalid_argument);
}

TEST(ContrastOptionsTest, SchemeNamesRoundTrip) {
  for (ContrastScheme s : {ContrastScheme::kFullContrast, ContrastScheme::kColourContrast,
                           ContrastScheme::kHalfContrast, ContrastScheme::kBlurredHalfContrast}) {
    const auto parsed = ParseContrastScheme(ContrastSchemeName(s));
    ASSERT_TRUE(parsed.has_value()) << ContrastSchemeName(s);
    EXPECT_EQ(*parsed, s);
  }
  EXPECT_EQ(ParseContrastScheme("color"), ContrastScheme::kColourContrast);
  EXPECT_FALSE(ParseContrastScheme("sobel").has_value());
}

}  // namespace
}  // namespace raven
