#include "raven/dense/hole_fill.h"

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include "raven/dense/disparity_select.h"

namespace raven::dense {
namespace {

constexpr float kInf = kUnknownDisparity;

cv::Mat Row(std::initializer_list<float> values) {
  cv::Mat m(1, static_cast<int>(values.size()), CV_32FC1);
  int i = 0;
  for (float v : values) m.at<float>(0, i++) = v;
  return m;
}

TEST(FillHolesBackground, TakesTheFartherNeighbourAndTheOnlyOneAtBorders) {
  cv::Mat d = Row({kInf, kInf, 5, kInf, kInf, 9, kInf, 2, kInf});
  cv::Mat status(d.size(), CV_8UC1, cv::Scalar(static_cast<int>(PixelStatus::kMismatch)));
  EXPECT_EQ(FillHolesBackground(d, status), 6);
  const float expected[] = {5, 5, 5, 5, 5, 9, 2, 2, 2};
  for (int x = 0; x < 9; ++x) EXPECT_FLOAT_EQ(d.at<float>(0, x), expected[x]) << x;
  EXPECT_EQ(status.at<uint8_t>(0, 0), static_cast<uint8_t>(PixelStatus::kFilled));
  // Known pixels keep their status.
  EXPECT_EQ(status.at<uint8_t>(0, 2), static_cast<uint8_t>(PixelStatus::kMismatch));
}

TEST(FillHolesBackground, EmptyRowsAreFilledAlongColumnsAndEmptyImagesStayEmpty) {
  cv::Mat d(3, 4, CV_32FC1, cv::Scalar(kInf));
  d.at<float>(0, 1) = 4;
  d.at<float>(2, 3) = 7;
  cv::Mat status(d.size(), CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(FillHolesBackground(d, status), 10);
  EXPECT_FLOAT_EQ(d.at<float>(0, 0), 4);
  EXPECT_FLOAT_EQ(d.at<float>(0, 3), 4);
  EXPECT_FLOAT_EQ(d.at<float>(1, 2), 4);  // between rows 0 (4) and 2 (7): the smaller
  EXPECT_FLOAT_EQ(d.at<float>(2, 0), 7);
  cv::Mat none(2, 2, CV_32FC1, cv::Scalar(kInf)), st(2, 2, CV_8UC1, cv::Scalar(0));
  EXPECT_EQ(FillHolesBackground(none, st), 0);
  EXPECT_TRUE(std::isinf(none.at<float>(1, 1)));
}

TEST(RemoveSpeckles, SmallIslandsGoLargeRegionsStay) {
  cv::Mat d(20, 20, CV_32FC1, cv::Scalar(10.0f));
  d(cv::Rect(5, 5, 2, 2)).setTo(30.0f);   // 4-pixel island
  d(cv::Rect(12, 2, 6, 6)).setTo(25.0f);  // 36 pixels
  d.at<float>(15, 15) = 10.4f;            // within the range of its neighbours
  cv::Mat status(d.size(), CV_8UC1, cv::Scalar(0)), fixed, buffer;
  EXPECT_EQ(RemoveSpeckles(d, status, 10, 1.0, fixed, buffer), 4);
  EXPECT_TRUE(std::isinf(d.at<float>(5, 5)));
  EXPECT_EQ(status.at<uint8_t>(6, 6), static_cast<uint8_t>(PixelStatus::kSpeckle));
  EXPECT_FLOAT_EQ(d.at<float>(3, 13), 25.0f);
  EXPECT_FLOAT_EQ(d.at<float>(15, 15), 10.4f);
  EXPECT_EQ(RemoveSpeckles(d, status, 0, 1.0, fixed, buffer), 0);  // off
}

}  // namespace
}  // namespace raven::dense

namespace raven::dense {
namespace {

// Piecewise-constant random disparities with holes and noise: many regions
// of every size, some crossing any strip border.
cv::Mat RandomRegions(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  cv::Mat coarse(h / 4 + 1, w / 4 + 1, CV_32FC1), d;
  std::uniform_int_distribution<int> level(0, 6);
  for (int y = 0; y < coarse.rows; ++y)
    for (int x = 0; x < coarse.cols; ++x) coarse.at<float>(y, x) = 4.0f * level(rng);
  cv::resize(coarse, d, cv::Size(w, h), 0, 0, cv::INTER_NEAREST);
  std::uniform_real_distribution<float> jitter(-0.4f, 0.4f);
  std::uniform_int_distribution<int> hole(0, 9);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      d.at<float>(y, x) += jitter(rng);
      if (hole(rng) == 0) d.at<float>(y, x) = kUnknownDisparity;
    }
  return d;
}

TEST(SpeckleFilter, SameAsOpenCvForAnyThreadCount) {
  for (const cv::Size size : {cv::Size(97, 61), cv::Size(40, 7), cv::Size(1, 30), cv::Size(13, 1)}) {
    const cv::Mat d = RandomRegions(size.width, size.height, size.area());
    cv::Mat ref = d.clone(), ref_status(d.size(), CV_8UC1, cv::Scalar(0)), fixed, buffer;
    const int ref_removed = RemoveSpeckles(ref, ref_status, 20, 1.0, fixed, buffer);
    if (size.area() > 1000) {
      EXPECT_GT(ref_removed, 50);
    }
    for (int threads : {1, 2, 3, 4, 7}) {
      WorkerPool pool(threads);
      SpeckleFilter filter;
      cv::Mat out = d.clone(), status(d.size(), CV_8UC1, cv::Scalar(0));
      EXPECT_EQ(filter.Run(out, status, 20, 1.0, pool), ref_removed) << threads << " threads";
      int differ = 0;
      for (int y = 0; y < d.rows; ++y)
        for (int x = 0; x < d.cols; ++x) {
          const float a = out.at<float>(y, x), b = ref.at<float>(y, x);
          differ += !(a == b || (std::isinf(a) && std::isinf(b)));
          differ += status.at<uint8_t>(y, x) != ref_status.at<uint8_t>(y, x);
        }
      EXPECT_EQ(differ, 0) << size << ", " << threads << " threads";
      // A second run on the same (warm) filter agrees with the first.
      cv::Mat again = d.clone(), again_status(d.size(), CV_8UC1, cv::Scalar(0));
      EXPECT_EQ(filter.Run(again, again_status, 20, 1.0, pool), ref_removed);
    }
  }
}

}  // namespace
}  // namespace raven::dense
