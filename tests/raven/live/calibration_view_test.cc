// Calibration mode (thesis 4.5): red cross-hairs over each image centre, and
// the readout's row error follows CONTRACT's register relation.
#include "raven/live/calibration_view.h"

#include <cmath>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

namespace raven::live {
namespace {

TEST(CalibrationView, RedCrossHairsOverBothCentres) {
  const cv::Mat left(120, 160, CV_8UC3, cv::Scalar(200, 200, 200)),
      right(120, 160, CV_8UC3, cv::Scalar(200, 200, 200));
  CalibrationReadout readout;
  CalibrationViewOptions options;  // 480 px per image -> scale 3
  cv::Mat out;
  DrawCalibrationView(left, right, readout, options, out);
  ASSERT_EQ(out.cols, 2 * 480 + 8);
  const cv::Vec3b red(0, 0, 255);
  // Centre of pixel (79.5, 59.5) at scale 3: about (239, 179); arms 90 px.
  for (int x0 : {0, 488}) {
    EXPECT_EQ(out.at<cv::Vec3b>(179, x0 + 239), red);
    EXPECT_EQ(out.at<cv::Vec3b>(179, x0 + 239 - 80), red);  // horizontal arm
    EXPECT_EQ(out.at<cv::Vec3b>(179 + 80, x0 + 239), red);  // vertical arm
    EXPECT_NE(out.at<cv::Vec3b>(20, x0 + 20), red);         // not elsewhere
  }
}

TEST(CalibrationView, ReadoutRowErrorIsTheWorstColumn) {
  RegistrationEstimate e;
  e.shift_px = -1.5;
  e.roll_deg = 0.5;
  e.confidence = 0.8;
  const CalibrationReadout r = MakeCalibrationReadout(e, 161);
  EXPECT_TRUE(r.valid);
  EXPECT_NEAR(r.row_error_px, 1.5 + std::tan(0.5 * CV_PI / 180) * 80, 1e-12);
  e.confidence = 0;
  EXPECT_FALSE(MakeCalibrationReadout(e, 161).valid);
}

// The live readout on a real misalignment: shift the left image down 2 rows
// and the view reports about +2 px.
TEST(CalibrationView, LiveEstimateSeesAShift) {
  cv::Mat right(120, 160, CV_8UC3);
  cv::RNG rng(7);
  rng.fill(right, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(right, right, cv::Size(5, 5), 1.5);
  cv::Mat left;
  const cv::Matx23d shift(1, 0, 0, 0, 1, 2);  // left row = right row + 2
  cv::warpAffine(right, left, shift, right.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const CalibrationReadout r = MakeCalibrationReadout(EstimateRegistration(left, right), 160);
  ASSERT_TRUE(r.valid);
  EXPECT_NEAR(r.shift_px, 2.0, 0.3);
  EXPECT_NEAR(r.row_error_px, 2.0, 0.5);
}

TEST(CalibrationView, RejectsMismatchedImages) {
  cv::Mat out;
  EXPECT_THROW(DrawCalibrationView(cv::Mat(10, 10, CV_8UC3), cv::Mat(10, 12, CV_8UC3), {}, {}, out),
               std::invalid_argument);
  CalibrationViewOptions bad;
  bad.cross_fraction = 0;
  EXPECT_NE(bad.Check().find("cross_fraction"), std::string::npos);
}

}  // namespace
}  // namespace raven::live
