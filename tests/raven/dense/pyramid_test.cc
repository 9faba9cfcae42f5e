#include "raven/dense/pyramid.h"

#include <algorithm>

#include <gtest/gtest.h>

namespace raven::dense {
namespace {

TEST(HalveImageRows, RoundedMeanOfEach2x2BlockOnAwkwardSizes) {
  for (const cv::Size size : {cv::Size(1, 1), cv::Size(2, 3), cv::Size(33, 5), cv::Size(64, 2), cv::Size(67, 9),
                              cv::Size(641, 7)}) {
    cv::Mat src(size, CV_8UC1);
    cv::randu(src, 0, 256);
    cv::Mat dst(HalfSize(size), CV_8UC1, cv::Scalar(7));
    // In two strips, as the matcher's threads make it.
    HalveImageRows(src, dst, 0, dst.rows / 2);
    HalveImageRows(src, dst, dst.rows / 2, dst.rows);
    for (int y = 0; y < dst.rows; ++y)
      for (int x = 0; x < dst.cols; ++x) {
        const int x0 = 2 * x, x1 = std::min(2 * x + 1, size.width - 1);
        const int y0 = 2 * y, y1 = std::min(2 * y + 1, size.height - 1);
        const int expected =
            (src.at<uint8_t>(y0, x0) + src.at<uint8_t>(y0, x1) + src.at<uint8_t>(y1, x0) + src.at<uint8_t>(y1, x1) + 2) /
            4;
        ASSERT_EQ(dst.at<uint8_t>(y, x), expected) << size << " at " << x << "," << y;
      }
  }
  EXPECT_EQ(HalfSize({641, 555}), cv::Size(321, 278));
}

}  // namespace
}  // namespace raven::dense
