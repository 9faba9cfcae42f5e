// Single-point contrast extraction on rendered crosses with exact centres.
#include "raven/calibration/crosshair_extraction.h"

#include <cmath>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "synthetic_targets.h"

namespace raven::calibration {
namespace {

using testing::CrossImage;
using testing::RenderCross;

struct Case {
  std::string name;
  CrossImage cross;
  double tolerance_px = 0.04;
  friend void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }
};

class SubpixelCentre : public ::testing::TestWithParam<Case> {};

TEST_P(SubpixelCentre, WithinAFewHundredthsOfAPixel) {
  const CrossImage& c = GetParam().cross;
  const CrosshairExtraction e = ExtractCrosshair(RenderCross(c));
  ASSERT_EQ(e.status, CrosshairStatus::kFound) << ToString(e.status);
  EXPECT_NEAR(e.centre_px.x, c.centre.x, GetParam().tolerance_px);
  EXPECT_NEAR(e.centre_px.y, c.centre.y, GetParam().tolerance_px);
  EXPECT_GT(e.contrast, 100.0);
  EXPECT_GE(e.profiles_used, 6);
}

std::vector<Case> Cases() {
  std::vector<Case> cases;
  CrossImage c;
  cases.push_back({"Centred", c});
  c.centre = {20.5, 98.25};
  cases.push_back({"NearTheCornerHalfPixel", c});
  c = CrossImage{};
  c.arm_px = 5;
  c.bar_px = 1.6;
  c.card_px = 8;
  c.centre = {133.71, 22.66};
  cases.push_back({"SmallFarCross", c});  // the thesis set's 3 m targets
  c = CrossImage{};
  c.arm_px = 11;
  c.bar_px = 3.3;
  c.card_px = 16;
  c.centre = {51.38, 80.92};
  cases.push_back({"LargeNearCross", c});  // ... its 1.5 m targets
  c = CrossImage{};
  c.roll_deg = 2.0;
  c.centre = {97.13, 41.4};
  cases.push_back({"RolledTwoDegrees", c});
  c = CrossImage{};
  c.noise_sigma = 6.0;
  c.seed = 9;
  cases.push_back({"NoisySixLevels", c, 0.08});  // three times the noise, three times the spread
  c = CrossImage{};
  c.size = cv::Size(640, 480);
  c.centre = {311.77, 250.1};
  c.arm_px = 30;
  c.bar_px = 9;
  c.card_px = 45;
  cases.push_back({"VgaImage", c});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Crosses, SubpixelCentre, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

TEST(ExtractCrosshair, TheStandBelowDoesNotPullTheCentre) {
  CrossImage c;
  c.stand = true;
  const CrosshairExtraction with = ExtractCrosshair(RenderCross(c));
  c.stand = false;
  const CrosshairExtraction without = ExtractCrosshair(RenderCross(c));
  ASSERT_EQ(with.status, CrosshairStatus::kFound);
  ASSERT_EQ(without.status, CrosshairStatus::kFound);
  EXPECT_NEAR(with.centre_px.y, without.centre_px.y, 0.01);
}

TEST(ExtractCrosshair, NoCrossIsNoContrast) {
  CrossImage c;
  c.bar_px = 0;  // the card alone
  c.stand = false;
  const CrosshairExtraction e = ExtractCrosshair(RenderCross(c));
  EXPECT_EQ(e.status, CrosshairStatus::kNoContrast);
  EXPECT_LT(e.contrast, 25.0);
}

TEST(ExtractCrosshair, SearchWindowRestrictsTheSearch) {
  CrossImage c;
  c.centre = {40.2, 60.3};
  const cv::Mat image = RenderCross(c);
  CrosshairExtractionOptions o;
  o.search_window = cv::Rect(100, 0, 60, 120);  // right side only: the cross is not there
  EXPECT_EQ(ExtractCrosshair(image, o).status, CrosshairStatus::kNoContrast);
  o.search_window = cv::Rect(20, 40, 40, 40);
  const CrosshairExtraction e = ExtractCrosshair(image, o);
  ASSERT_EQ(e.status, CrosshairStatus::kFound);
  EXPECT_NEAR(e.centre_px.x, 40.2, 0.05);
}

TEST(ExtractCrosshair, GreyImagesWorkToo) {
  const CrossImage c;
  cv::Mat gray;
  cv::cvtColor(RenderCross(c), gray, cv::COLOR_BGR2GRAY);
  const CrosshairExtraction e = ExtractCrosshair(gray);
  ASSERT_EQ(e.status, CrosshairStatus::kFound);
  EXPECT_NEAR(e.centre_px.x, c.centre.x, 0.04);
}

TEST(ExtractCrosshair, RefusesBadInput) {
  EXPECT_THROW(ExtractCrosshair(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(ExtractCrosshair(cv::Mat(120, 160, CV_32F)), std::invalid_argument);
  CrosshairExtractionOptions o;
  o.min_contrast = 0;
  EXPECT_THROW(ExtractCrosshair(cv::Mat(120, 160, CV_8UC1, cv::Scalar(0)), o),
               std::invalid_argument);
  EXPECT_NE(o.Check().find("min_contrast"), std::string::npos);
}

}  // namespace
}  // namespace raven::calibration
