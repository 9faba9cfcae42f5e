#include "raven/sim/sign_drawing.h"

#include <cmath>
#include <map>
#include <stdexcept>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace raven::sim {
namespace {

std::vector<std::string> AllLabels() {
  auto labels = LibrarySignLabels();
  for (const auto& d : DistractorSignLabels()) labels.push_back(d);
  return labels;
}

// The sign composited over mid grey, as a camera would see it on a plain
// background.
cv::Mat OnGrey(const cv::Mat& bgra) {
  cv::Mat out(bgra.size(), CV_32FC3);
  for (int r = 0; r < bgra.rows; ++r)
    for (int c = 0; c < bgra.cols; ++c) {
      const cv::Vec4b p = bgra.at<cv::Vec4b>(r, c);
      const float a = p[3] / 255.0f;
      for (int k = 0; k < 3; ++k) out.at<cv::Vec3f>(r, c)[k] = p[k] * a + 128.0f * (1 - a);
    }
  return out;
}

// Area of the shape as a fraction of the square, from the geometry the
// drawings are defined by.
double ExpectedAreaFraction(const std::string& label) {
  const double t = 0.5 * std::tan(M_PI / 8.0);
  const double octagon = 1.0 - 2.0 * (0.5 - t) * (0.5 - t);
  static const std::map<std::string, double> areas = {
      {"stop", octagon},        {"yield", 0.5 * std::sqrt(3.0) / 2.0},
      {"do-not-enter", M_PI / 4}, {"merge-left", 0.5},
      {"crosswalk", 0.5},       {"speed-limit", 0.8},
      {"one-way", 1.0 / 3.0},   {"no-parking", 1.0},
      {"school", 1.0 - 0.5 * 0.42},
  };
  return areas.at(label);
}

TEST(SignDrawingTest, LabelsAreTheThesisLibraryAndFourDistractors) {
  EXPECT_EQ(LibrarySignLabels(),
            (std::vector<std::string>{"crosswalk", "do-not-enter", "merge-left", "stop", "yield"}));
  const auto d = DistractorSignLabels();
  EXPECT_EQ(d.size(), 4u);
  for (const auto& label : d)
    for (const auto& lib : LibrarySignLabels()) EXPECT_NE(label, lib);
}

TEST(SignDrawingTest, PhysicalSizes) {
  EXPECT_DOUBLE_EQ(SignDimensions("stop").width_m, 0.75);
  EXPECT_DOUBLE_EQ(SignDimensions("stop").height_m, 0.75);
  EXPECT_DOUBLE_EQ(SignDimensions("yield").width_m, 0.9);
  EXPECT_NEAR(SignDimensions("yield").height_m, 0.9 * std::sqrt(3.0) / 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(SignDimensions("do-not-enter").width_m, 0.75);
  EXPECT_DOUBLE_EQ(SignDimensions("merge-left").nominal_m, 0.75);
  EXPECT_NEAR(SignDimensions("merge-left").width_m, 0.75 * std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(SignDimensions("crosswalk").nominal_m, 0.75);
  EXPECT_THROW(SignDimensions("banana"), std::invalid_argument);
}

class SignShapeTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SignShapeTest, DrawsWithPlausibleAlphaMaskAndExtent) {
  const std::string label = GetParam();
  constexpr int kSize = 256;
  const cv::Mat sign = DrawSign(label, kSize);
  ASSERT_EQ(sign.type(), CV_8UC4);
  ASSERT_EQ(sign.rows, kSize);
  ASSERT_EQ(sign.cols, kSize);
  std::vector<cv::Mat> ch;
  cv::split(sign, ch);
  const cv::Mat inside = ch[3] > 127;
  const double area = cv::countNonZero(inside) / static_cast<double>(kSize * kSize);
  EXPECT_NEAR(area, ExpectedAreaFraction(label), 0.02) << label;
  // Transparent texels carry no colour.
  for (int k = 0; k < 3; ++k) EXPECT_EQ(cv::countNonZero(ch[k] & (ch[3] == 0)), 0) << label;
  // The shape's extent is SignDimensions' width and height, centred.
  const cv::Rect box = cv::boundingRect(inside);
  const SignSize size = SignDimensions(label);
  const double canvas = std::max(size.width_m, size.height_m);
  EXPECT_NEAR(box.width, kSize * size.width_m / canvas, 2.0) << label;
  EXPECT_NEAR(box.height, kSize * size.height_m / canvas, 2.0) << label;
  EXPECT_NEAR(box.x + 0.5 * box.width, 0.5 * kSize, 1.5) << label;
  EXPECT_NEAR(box.y + 0.5 * box.height, 0.5 * kSize, 1.5) << label;
}

INSTANTIATE_TEST_SUITE_P(AllSigns, SignShapeTest, ::testing::ValuesIn(AllLabels()),
                         [](const auto& info) {
                           std::string name = info.param;
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

TEST(SignDrawingTest, SignsAreMutuallyDistinct) {
  const auto labels = AllLabels();
  std::vector<cv::Mat> images;
  for (const auto& l : labels) images.push_back(OnGrey(DrawSign(l, 96)));
  for (size_t i = 0; i < labels.size(); ++i)
    for (size_t j = i + 1; j < labels.size(); ++j) {
      cv::Mat diff;
      cv::absdiff(images[i], images[j], diff);
      const cv::Scalar m = cv::mean(diff);
      const double mad = (m[0] + m[1] + m[2]) / 3.0;
      EXPECT_GT(mad, 15.0) << labels[i] << " vs " << labels[j];
    }
}

TEST(SignDrawingTest, ColoursFollowTheDesigns) {
  auto mean_inside = [](const std::string& label) {
    const cv::Mat s = DrawSign(label, 128);
    std::vector<cv::Mat> ch;
    cv::split(s, ch);
    cv::Mat bgr;
    cv::merge(std::vector<cv::Mat>{ch[0], ch[1], ch[2]}, bgr);
    return cv::mean(bgr, ch[3] > 127);
  };
  const cv::Scalar stop = mean_inside("stop");
  EXPECT_GT(stop[2], stop[1] + 60) << "stop is mostly red";
  const cv::Scalar dne = mean_inside("do-not-enter");
  EXPECT_GT(dne[2], dne[1] + 40) << "do-not-enter is mostly red";
  const cv::Scalar merge = mean_inside("merge-left");
  EXPECT_GT(merge[2], merge[0] + 80) << "merge-left is yellow";
  EXPECT_GT(merge[1], merge[0] + 60) << "merge-left is yellow";
  const cv::Scalar yield = mean_inside("yield");
  EXPECT_GT(yield[2], 150) << "yield is red and white";
}

TEST(SignDrawingTest, UnknownLabelAndBadSizeThrow) {
  EXPECT_THROW(DrawSign("speed-bump", 64), std::invalid_argument);
  EXPECT_THROW(DrawSign("stop", 4), std::invalid_argument);
}

}  // namespace
}  // namespace raven::sim
