#include "raven/dense/dense_metrics.h"

#include <filesystem>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../testing/temp_dir.h"

namespace raven::dense {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(EvaluateDisparity, MissingCountsAsBadAndD1NeedsBothThresholds) {
  // Truth: 0 unknown, then 10, 10, 100, 100, 50.
  cv::Mat truth = (cv::Mat_<float>(1, 6) << 0, 10, 10, 100, 100, 50);
  // Estimates: anything, exact, 2.5 off (bad-2, not D1: 2.5 <= 3), 4 off of
  // 100 (bad-2 and > 3 px but only 4 %: not D1), missing, 10 off (both).
  cv::Mat est = (cv::Mat_<float>(1, 6) << 99, 10, 12.5, 104, kInf, 60);
  const DisparityErrorStats s = EvaluateDisparity(est, truth, 2.0);
  EXPECT_EQ(s.known, 5);
  EXPECT_EQ(s.estimated, 4);
  EXPECT_EQ(s.bad, 4);
  EXPECT_EQ(s.d1_bad, 2);
  EXPECT_DOUBLE_EQ(s.bad_rate(), 0.8);
  EXPECT_DOUBLE_EQ(s.d1_rate(), 0.4);
  EXPECT_DOUBLE_EQ(s.coverage(), 0.8);
  EXPECT_DOUBLE_EQ(s.mean_abs_error_px(), (0 + 2.5 + 4 + 10) / 4.0);
  EXPECT_EQ(EvaluateDisparity(est, truth, 3.0).bad, 3);
  EXPECT_THROW(EvaluateDisparity(est, cv::Mat(1, 5, CV_32FC1), 2.0), std::invalid_argument);
}

TEST(HalveStereoPairWithTruth, AveragesKnownBlocksAndHalvesDisparities) {
  StereoPairWithTruth p;
  p.left = cv::Mat(4, 4, CV_8UC3, cv::Scalar(100, 100, 100));
  p.right = p.left.clone();
  p.truth_px = (cv::Mat_<float>(4, 4) << 10, 12, 0, 20,  //
                10, 12, 20, 20,                         //
                40, 40, 8, 8,                           //
                40, 40, 8, 8);
  HalveStereoPairWithTruth(p);
  ASSERT_EQ(p.truth_px.size(), cv::Size(2, 2));
  EXPECT_FLOAT_EQ(p.truth_px.at<float>(0, 0), 5.5f);  // mean 11, halved
  EXPECT_FLOAT_EQ(p.truth_px.at<float>(0, 1), 0.0f);  // one unknown in the block
  EXPECT_FLOAT_EQ(p.truth_px.at<float>(1, 0), 20.0f);
  EXPECT_FLOAT_EQ(p.truth_px.at<float>(1, 1), 4.0f);
  EXPECT_EQ(p.left.size(), cv::Size(2, 2));
}

TEST(LoadStereoPairWithTruth, ReadsPngTruthWithScaleAndNamesBadFiles) {
  raven::testing::TempDir dir;
  cv::Mat img(6, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::imwrite(dir / "l.png", img);
  cv::imwrite(dir / "r.png", img);
  cv::Mat gt(6, 8, CV_16UC1, cv::Scalar(64));
  cv::imwrite(dir / "gt.png", gt);
  const StereoPairWithTruth p = LoadStereoPairWithTruth(dir / "l.png", dir / "r.png", dir / "gt.png", 4.0);
  EXPECT_FLOAT_EQ(p.truth_px.at<float>(2, 2), 16.0f);
  try {
    LoadStereoPairWithTruth(dir / "l.png", dir / "nope.png", dir / "gt.png");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nope.png"), std::string::npos);
  }
}

}  // namespace
}  // namespace raven::dense
