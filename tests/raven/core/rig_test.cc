#include "raven/core/rig.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace raven {
namespace {

using ::testing::HasSubstr;

TEST(RigCheck, DefaultRigIsValid) { EXPECT_EQ(Rig{}.Check(), ""); }

TEST(RigCheck, NamesTheBadField) {
  Rig rig;
  rig.baseline_m = -0.5;
  EXPECT_THAT(rig.Check(), HasSubstr("baseline_m"));
  rig = Rig{};
  rig.baseline_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(rig.Check(), HasSubstr("baseline_m"));
  rig = Rig{};
  rig.hfov_deg = 180;
  EXPECT_THAT(rig.Check(), HasSubstr("hfov_deg"));
  rig = Rig{};
  rig.vfov_deg = std::numeric_limits<double>::infinity();
  EXPECT_THAT(rig.Check(), HasSubstr("vfov_deg"));
  rig = Rig{};
  rig.image_width = 1;
  EXPECT_THAT(rig.Check(), HasSubstr("image_width"));
  rig = Rig{};
  rig.image_height = 100000;
  EXPECT_THAT(rig.Check(), HasSubstr("image_height"));
  rig = Rig{};
  rig.camera_height_m = -1;
  EXPECT_THAT(rig.Check(), HasSubstr("camera_height_m"));
  rig = Rig{};
  rig.alpha_model = LinearAngleModel{0.0, 1.0};
  EXPECT_THAT(rig.Check(), HasSubstr("alpha_model"));
}

OpenCvCalibration GoodCalibration() {
  OpenCvCalibration c;
  c.M1 = (cv::Mat_<double>(3, 3) << 100, 0, 80, 0, 100, 60, 0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -0.5, 0, 0);
  return c;
}

TEST(RigCheck, CalibrationMatrices) {
  Rig rig;
  rig.calibration = GoodCalibration();
  EXPECT_EQ(rig.Check(), "");

  rig.calibration->R = cv::Mat::zeros(3, 3, CV_64F);
  EXPECT_THAT(rig.Check(), HasSubstr("R: not a rotation"));

  rig.calibration = GoodCalibration();
  rig.calibration->M1.at<double>(0, 0) = 0;
  EXPECT_THAT(rig.Check(), HasSubstr("M1"));

  rig.calibration = GoodCalibration();
  rig.calibration->D2 = cv::Mat::zeros(1, 3, CV_64F);
  EXPECT_THAT(rig.Check(), HasSubstr("D2"));

  rig.calibration = GoodCalibration();
  rig.calibration->T = cv::Mat::zeros(3, 1, CV_64F);
  EXPECT_THAT(rig.Check(), HasSubstr("T"));

  rig.calibration = GoodCalibration();
  rig.calibration->M2.at<double>(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(rig.Check(), HasSubstr("M2: not finite"));
}

}  // namespace
}  // namespace raven
