#include "raven/core/supplementary_gray.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

namespace raven {
namespace {

// Index of the first differing pixel, or "" when a and b are equal.
::testing::AssertionResult BitExact(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type())
    return ::testing::AssertionFailure() << "shape differs: " << a.size() << " "
                                         << cv::typeToString(a.type()) << " vs " << b.size()
                                         << " " << cv::typeToString(b.type());
  for (int y = 0; y < a.rows; ++y)
    for (int x = 0; x < a.cols; ++x)
      if (a.at<uint8_t>(y, x) != b.at<uint8_t>(y, x))
        return ::testing::AssertionFailure()
               << "pixel (x " << x << ", y " << y << "): " << int{a.at<uint8_t>(y, x)} << " vs "
               << int{b.at<uint8_t>(y, x)};
  return ::testing::AssertionSuccess();
}

TEST(SupplementaryGray, KnownValuesRoundToNearest) {
  // (B, G, R) -> round((B + G + R) / 3); fractions are 0, 1/3 or 2/3.
  const struct {
    cv::Vec3b bgr;
    int gray;
  } cases[] = {{{0, 0, 0}, 0},       {{0, 0, 1}, 0},       {{0, 1, 1}, 1},
               {{1, 1, 1}, 1},       {{255, 255, 255}, 255}, {{255, 255, 254}, 255},
               {{255, 254, 254}, 254}, {{10, 20, 30}, 20},   {{0, 0, 255}, 85},
               {{0, 255, 255}, 170},  {{100, 0, 0}, 33},     {{101, 0, 0}, 34}};
  for (const auto& c : cases) {
    cv::Mat bgr(1, 1, CV_8UC3, cv::Scalar(c.bgr[0], c.bgr[1], c.bgr[2]));
    cv::Mat fast, reference;
    SupplementaryGray(bgr, fast);
    SupplementaryGrayReference(bgr, reference);
    EXPECT_EQ(int{reference.at<uint8_t>(0, 0)}, c.gray) << c.bgr;
    EXPECT_EQ(int{fast.at<uint8_t>(0, 0)}, c.gray) << c.bgr;
  }
}

TEST(SupplementaryGray, EverySumMatchesTheReference) {
  // One pixel per possible sum 0..765, in a row long enough for the SIMD
  // path and its tail: the multiply-shift division must be exact for all.
  cv::Mat bgr(1, 766, CV_8UC3);
  for (int s = 0; s <= 765; ++s) {
    const int b = std::min(s, 255), g = std::min(s - b, 255), r = s - b - g;
    bgr.at<cv::Vec3b>(0, s) = cv::Vec3b(static_cast<uint8_t>(b), static_cast<uint8_t>(g),
                                        static_cast<uint8_t>(r));
  }
  cv::Mat fast, reference;
  SupplementaryGray(bgr, fast);
  SupplementaryGrayReference(bgr, reference);
  EXPECT_TRUE(BitExact(fast, reference));
  for (int s = 0; s <= 765; ++s)
    ASSERT_EQ(int{reference.at<uint8_t>(0, s)}, static_cast<int>(std::lround(s / 3.0))) << s;
}

class SupplementaryGraySizes : public ::testing::TestWithParam<cv::Size> {};

TEST_P(SupplementaryGraySizes, FastIsBitExactWithReferenceOnRandomImages) {
  const cv::Size size = GetParam();
  std::mt19937 rng(1234u + static_cast<unsigned>(size.area()));
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 3; ++trial) {
    cv::Mat bgr(size, CV_8UC3);
    for (int y = 0; y < bgr.rows; ++y)
      for (int x = 0; x < bgr.cols; ++x)
        bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(byte(rng)),
                                            static_cast<uint8_t>(byte(rng)),
                                            static_cast<uint8_t>(byte(rng)));
    cv::Mat fast, reference;
    SupplementaryGray(bgr, fast);
    SupplementaryGrayReference(bgr, reference);
    EXPECT_EQ(fast.type(), CV_8UC1);
    EXPECT_TRUE(BitExact(fast, reference)) << size;
  }
}

INSTANTIATE_TEST_SUITE_P(AwkwardSizes, SupplementaryGraySizes,
                         ::testing::Values(cv::Size(1, 1), cv::Size(7, 3), cv::Size(15, 2),
                                           cv::Size(16, 1), cv::Size(17, 5), cv::Size(33, 9),
                                           cv::Size(161, 121), cv::Size(640, 4)),
                         [](const ::testing::TestParamInfo<cv::Size>& info) {
                           return std::to_string(info.param.width) + "x" +
                                  std::to_string(info.param.height);
                         });

TEST(SupplementaryGray, WorksOnNonContinuousRegions) {
  std::mt19937 rng(7);
  cv::Mat big(40, 53, CV_8UC3);
  cv::randu(big, 0, 256);
  const cv::Mat roi = big(cv::Rect(3, 5, 37, 21));  // rows have a stride > 3 * cols
  ASSERT_FALSE(roi.isContinuous());
  cv::Mat fast, reference;
  SupplementaryGray(roi, fast);
  SupplementaryGrayReference(roi.clone(), reference);
  EXPECT_TRUE(BitExact(fast, reference));
}

TEST(SupplementaryGray, ReusesTheOutputBuffer) {
  cv::Mat bgr(12, 20, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat gray;
  SupplementaryGray(bgr, gray);
  const uint8_t* data = gray.data;
  bgr.setTo(cv::Scalar(90, 60, 30));
  SupplementaryGray(bgr, gray);
  EXPECT_EQ(gray.data, data);
  EXPECT_EQ(int{gray.at<uint8_t>(11, 19)}, 60);
}

TEST(SupplementaryGray, RefusesWrongInput) {
  cv::Mat gray;
  EXPECT_THROW(SupplementaryGray(cv::Mat(), gray), std::invalid_argument);
  EXPECT_THROW(SupplementaryGray(cv::Mat(4, 4, CV_8UC1), gray), std::invalid_argument);
  EXPECT_THROW(SupplementaryGrayReference(cv::Mat(4, 4, CV_16UC3), gray), std::invalid_argument);
  cv::Mat same(4, 4, CV_8UC3, cv::Scalar::all(9));
  EXPECT_THROW(SupplementaryGray(same, same), std::invalid_argument);
  try {
    SupplementaryGray(cv::Mat(2, 2, CV_32FC3), gray);
    FAIL() << "expected an exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("CV_8UC3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace raven
