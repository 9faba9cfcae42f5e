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

TEST(RigCheck, PolynomialModels) {
  Rig rig;
  cv::Mat a = cv::Mat::zeros(2, 1, CV_64F);
  a.at<double>(1, 0) = 28.0;  // alpha = 28 un degrees
  rig.alpha_poly = PolynomialAngleModel{a};
  EXPECT_EQ(rig.Check(), "");
  rig.alpha_poly->coefficients = -a;  // alpha falling with the column
  EXPECT_THAT(rig.Check(), HasSubstr("alpha_poly: alpha must grow with the column"));
  rig.alpha_poly->coefficients = cv::Mat::zeros(9, 1, CV_64F);
  EXPECT_THAT(rig.Check(), HasSubstr("alpha_poly: at most 8x8"));
  rig.alpha_poly->coefficients = cv::Mat(2, 1, CV_32F, cv::Scalar(1));
  EXPECT_THAT(rig.Check(), HasSubstr("alpha_poly: expected a real (CV_64F) matrix"));
  rig.alpha_poly.reset();
  cv::Mat b = cv::Mat::zeros(1, 2, CV_64F);
  b.at<double>(0, 1) = 20.0;  // beta rising with the row: upside down
  rig.beta_poly = PolynomialAngleModel{b};
  EXPECT_THAT(rig.Check(), HasSubstr("beta_poly: beta must fall with the row"));
  b.at<double>(0, 1) = NAN;
  EXPECT_THAT(rig.Check(), HasSubstr("beta_poly: not finite"));
}

TEST(RigCheck, RangeModels) {
  Rig rig;
  rig.range_models = {RangeBandModel{0, 20, {0.34, -27}, {-0.34, 20}},
                      RangeBandModel{20, 60, {0.34, -27}, {-0.34, 20}}};
  EXPECT_EQ(rig.Check(), "");
  rig.range_models[1].min_disparity_px = 19;
  EXPECT_THAT(rig.Check(), HasSubstr("range_models[1]: bands must be sorted"));
  rig.range_models[1].min_disparity_px = 70;
  EXPECT_THAT(rig.Check(), HasSubstr("range_models[1]: min_disparity_px must be < max"));
  rig.range_models[1].min_disparity_px = 20;
  rig.range_models[0].beta.slope_deg_per_px = 0;
  EXPECT_THAT(rig.Check(), HasSubstr("range_models[0]: slopes must not be 0"));
  rig.range_models[0].beta.slope_deg_per_px = INFINITY;
  EXPECT_THAT(rig.Check(), HasSubstr("range_models[0]: not finite"));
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
