#include "raven/features/horizontal_blur.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "feature_test_images.h"

namespace raven {
namespace {

cv::Mat RandomGray(cv::Size size, uint64_t seed) {
  cv::Mat gray(size, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(gray, cv::RNG::UNIFORM, 0, 256);
  return gray;
}

cv::Mat Row(std::initializer_list<int> values) {
  cv::Mat row(1, static_cast<int>(values.size()), CV_8UC1);
  int i = 0;
  for (int v : values) row.at<uint8_t>(0, i++) = static_cast<uint8_t>(v);
  return row;
}

TEST(HorizontalBlurTest, KnownValuesOfTheBinomialKernels) {
  cv::Mat out;
  // [1 2 1] / 4, rounded half up, replicate border.
  HorizontalBinomialBlurReference(Row({0, 0, 100, 0, 0, 255}), 3, out);
  EXPECT_EQ(out.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(out.at<uint8_t>(0, 1), 25);   // (0 + 0 + 100 + 2) / 4
  EXPECT_EQ(out.at<uint8_t>(0, 2), 50);   // (0 + 200 + 0 + 2) / 4
  EXPECT_EQ(out.at<uint8_t>(0, 3), 25);
  EXPECT_EQ(out.at<uint8_t>(0, 4), 64);   // (0 + 0 + 255 + 2) / 4 = 64.25
  EXPECT_EQ(out.at<uint8_t>(0, 5), 191);  // (0 + 510 + 255 + 2) / 4 = 191.75 -> 191
  // [1 4 6 4 1] / 16 on a single bright pixel.
  HorizontalBinomialBlurReference(Row({0, 0, 0, 160, 0, 0, 0}), 5, out);
  EXPECT_EQ(out.at<uint8_t>(0, 1), 10);  // (160 + 8) / 16
  EXPECT_EQ(out.at<uint8_t>(0, 2), 40);
  EXPECT_EQ(out.at<uint8_t>(0, 3), 60);
  EXPECT_EQ(out.at<uint8_t>(0, 4), 40);
  EXPECT_EQ(out.at<uint8_t>(0, 5), 10);
  // Width 1 copies; constant rows stay constant at every width.
  const cv::Mat random = RandomGray(cv::Size(40, 3), 5);
  HorizontalBinomialBlur(random, 1, out);
  EXPECT_EQ(cv::norm(out, random, cv::NORM_INF), 0.0);
  for (int width = 3; width <= kMaxHorizontalBlurWidth; width += 2) {
    const cv::Mat flat(4, 50, CV_8UC1, cv::Scalar(255));
    HorizontalBinomialBlur(flat, width, out);
    EXPECT_EQ(cv::norm(out, flat, cv::NORM_INF), 0.0) << "width " << width;
  }
}

TEST(HorizontalBlurTest, CancelsThePeriodTwoPatternAndKeepsVerticalStructure) {
  // Alternating columns 60 / 160 (period 2 px): every binomial kernel of
  // width >= 3 has zero response at that frequency.
  cv::Mat stripes(6, 64, CV_8UC1);
  for (int x = 0; x < stripes.cols; ++x) stripes.col(x).setTo(x % 2 == 0 ? 60 : 160);
  for (int width = 3; width <= kMaxHorizontalBlurWidth; width += 2) {
    cv::Mat out;
    HorizontalBinomialBlur(stripes, width, out);
    double lo = 0, hi = 0;
    // Away from the replicated border the blurred stripes are flat.
    cv::minMaxLoc(out(cv::Rect(width, 0, stripes.cols - 2 * width, stripes.rows)), &lo, &hi);
    EXPECT_LE(hi - lo, 1.0) << "width " << width;  // 110 or 111: rounding only
  }
  // Only horizontal: a horizontal edge (rows differ) passes unchanged.
  cv::Mat rows(8, 30, CV_8UC1, cv::Scalar(20));
  rows.rowRange(4, 8).setTo(200);
  cv::Mat out;
  HorizontalBinomialBlur(rows, 5, out);
  EXPECT_EQ(cv::norm(out, rows, cv::NORM_INF), 0.0);
}

class HorizontalBlurExactnessTest : public ::testing::TestWithParam<int> {};

TEST_P(HorizontalBlurExactnessTest, FastEqualsReferenceOnAwkwardSizes) {
  const int width = GetParam();
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(2, 2), cv::Size(3, 7), cv::Size(7, 3),
                              cv::Size(16, 2), cv::Size(17, 2), cv::Size(21, 3), cv::Size(33, 2),
                              cv::Size(161, 121), cv::Size(1280, 4)}) {
    const cv::Mat gray = RandomGray(size, static_cast<uint64_t>(size.area() * 31 + width));
    cv::Mat fast, reference;
    HorizontalBinomialBlur(gray, width, fast);
    HorizontalBinomialBlurReference(gray, width, reference);
    ASSERT_EQ(cv::norm(fast, reference, cv::NORM_INF), 0.0) << size << " width " << width;
  }
  // Non-continuous view.
  const cv::Mat big = RandomGray(cv::Size(120, 30), 11);
  const cv::Mat view = big(cv::Rect(5, 3, 77, 20));
  cv::Mat fast, reference;
  HorizontalBinomialBlur(view, width, fast);
  HorizontalBinomialBlurReference(view, width, reference);
  EXPECT_EQ(cv::norm(fast, reference, cv::NORM_INF), 0.0);
}

INSTANTIATE_TEST_SUITE_P(Widths, HorizontalBlurExactnessTest, ::testing::Values(1, 3, 5, 7, 9),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return "Width" + std::to_string(info.param);
                         });

TEST(HorizontalBlurTest, RejectsBadArguments) {
  cv::Mat out;
  const cv::Mat gray = RandomGray(cv::Size(10, 4), 1);
  EXPECT_THROW(HorizontalBinomialBlur(gray, 2, out), std::invalid_argument);
  EXPECT_THROW(HorizontalBinomialBlur(gray, 0, out), std::invalid_argument);
  EXPECT_THROW(HorizontalBinomialBlur(gray, 11, out), std::invalid_argument);
  EXPECT_THROW(HorizontalBinomialBlurReference(gray, 4, out), std::invalid_argument);
  EXPECT_THROW(HorizontalBinomialBlur(cv::Mat(), 3, out), std::invalid_argument);
  EXPECT_THROW(HorizontalBinomialBlur(cv::Mat(4, 4, CV_8UC3), 3, out), std::invalid_argument);
  cv::Mat same = gray.clone();
  EXPECT_THROW(HorizontalBinomialBlur(same, 3, same), std::invalid_argument);
}

}  // namespace
}  // namespace raven
