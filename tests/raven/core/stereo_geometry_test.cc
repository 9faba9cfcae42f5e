#include "raven/core/stereo_geometry.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "geometry_matchers.h"

namespace raven {
namespace {

using raven::testing::PointNearRelative;
constexpr double kDeg = std::numbers::pi / 180.0;

// An OpenCV calibration that describes exactly the ideal view-angle rig.
OpenCvCalibration IdealCalibration(const Rig& rig) {
  const double fx = 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * kDeg);
  const double fy = 0.5 * rig.image_height / std::tan(0.5 * rig.vfov_deg * kDeg);
  OpenCvCalibration c;
  c.M1 = (cv::Mat_<double>(3, 3) << fx, 0, 0.5 * (rig.image_width - 1), 0, fy,
          0.5 * (rig.image_height - 1), 0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = cv::Mat::zeros(1, 5, CV_64F);
  c.D2 = cv::Mat::zeros(1, 5, CV_64F);
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -rig.baseline_m, 0, 0);
  return c;
}

// A realistic cheap rig: barrel distortion, a slight rotation, a small offset.
Rig DistortedRig() {
  Rig rig;
  rig.image_width = 320;
  rig.image_height = 240;
  rig.hfov_deg = 55;
  rig.vfov_deg = 41;
  OpenCvCalibration c = IdealCalibration(rig);
  c.M2.at<double>(0, 2) += 3.0;
  c.M2.at<double>(1, 1) *= 1.01;
  c.D1 = (cv::Mat_<double>(1, 5) << -0.18, 0.03, 0.001, -0.0005, 0);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.16, 0.02, -0.0008, 0.0004, 0);
  cv::Rodrigues(cv::Vec3d(0.004, -0.01, 0.007), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -0.5, 0.01, 0.003);
  rig.baseline_m = cv::norm(c.T);
  rig.calibration = c;
  return rig;
}

TEST(StereoGeometry, FactoryPicksThePathTheRigDescribes) {
  Rig rig;
  EXPECT_FALSE(MakeStereoGeometry(rig)->NeedsRectification());
  rig.calibration = IdealCalibration(rig);
  EXPECT_TRUE(MakeStereoGeometry(rig)->NeedsRectification());
}

TEST(RectifiedStereo, IdealCalibrationEqualsTheViewAngleModel) {
  // Square pixels: stereoRectify gives both rectified cameras one focal
  // length, so only then are rectified and raw pixels the same.
  Rig rig;
  rig.vfov_deg = 2.0 * std::atan(std::tan(0.5 * rig.hfov_deg * kDeg) * rig.image_height /
                                 rig.image_width) / kDeg;
  const ViewAngleStereo view_angle(rig);
  rig.calibration = IdealCalibration(rig);
  const RectifiedStereo rectified(rig);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> col(0, 159), row(0, 119), disparity(0.3, 30);
  for (int i = 0; i < 200; ++i) {
    const double u = col(rng), v = row(rng), d = disparity(rng);
    const Triangulation a = view_angle.Triangulate(u, v, d);
    const Triangulation b = rectified.Triangulate(u, v, d);
    ASSERT_EQ(a.status, TriangulationStatus::kOk);
    ASSERT_EQ(b.status, TriangulationStatus::kOk);
    EXPECT_THAT(b.point_m, PointNearRelative(a.point_m, 1e-9));
  }
}

TEST(RectifiedStereo, ProjectThenTriangulateOverTheFieldOfView) {
  const Rig rig = DistortedRig();
  const RectifiedStereo geometry(rig);
  int checked = 0;
  for (double ax = -25; ax <= 25; ax += 5) {
    for (double ay = -18; ay <= 18; ay += 6) {
      for (double range : {0.6, 2.0, 8.0, 40.0, 200.0}) {
        const Eigen::Vector3d p(range * std::tan(ax * kDeg), range * std::tan(ay * kDeg), range);
        const auto q = geometry.Project(p);
        ASSERT_TRUE(q.has_value());
        EXPECT_NEAR(q->v_left, q->v_right, 1e-9);  // rectified: rows are epipolar
        const Triangulation t = geometry.Triangulate(q->u_right, q->v_right, q->disparity_px());
        ASSERT_EQ(t.status, TriangulationStatus::kOk);
        EXPECT_THAT(t.point_m, PointNearRelative(p, 1e-9));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 300);
}

// A rectified pixel's triangulated points lie on its right ray, at their z.
TEST(RectifiedStereo, TriangulatedPointsLieOnTheRightRay) {
  const RectifiedStereo geometry(DistortedRig());
  int checked = 0;
  for (double u = 3; u < 160; u += 17)
    for (double v = 2; v < 120; v += 13)
      for (double d : {1.5, 6.0, 25.0}) {
        const Triangulation t = geometry.Triangulate(u, v, d);
        if (t.status != TriangulationStatus::kOk) continue;
        const std::optional<Eigen::Vector3d> ray = geometry.RightRay(u, v, d);
        ASSERT_TRUE(ray.has_value());
        EXPECT_DOUBLE_EQ(ray->z(), 1.0);
        EXPECT_THAT(Eigen::Vector3d(*ray * t.point_m.z()), PointNearRelative(t.point_m, 1e-12));
        ++checked;
      }
  EXPECT_GT(checked, 200);
}

// Project() must give the coordinates the rectification maps put the point at.
TEST(RectifiedStereo, ProjectionAgreesWithOpenCvUndistortRectify) {
  const Rig rig = DistortedRig();
  const RectifiedStereo geometry(rig);
  const OpenCvCalibration& c = *rig.calibration;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(1.0, 0.5, 6.0), Eigen::Vector3d(-2, -1.2, 9),
                                  Eigen::Vector3d(0.1, 0.05, 30)}) {
    // Raw pixels through OpenCV's own model: right camera at the origin
    // (OpenCV axes), left camera = R^T (x_right - T).
    const cv::Point3d in_right(p.x(), -p.y(), p.z());
    std::vector<cv::Point2d> raw_right, raw_left;
    cv::projectPoints(std::vector<cv::Point3d>{in_right}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0),
                      c.M2, c.D2, raw_right);
    cv::Mat Rt = c.R.t();
    cv::Mat tvec = -Rt * c.T;
    cv::Mat rvec;
    cv::Rodrigues(Rt, rvec);
    cv::projectPoints(std::vector<cv::Point3d>{in_right}, rvec, tvec, c.M1, c.D1, raw_left);
    std::vector<cv::Point2d> rect_right, rect_left;
    cv::undistortPoints(raw_right, rect_right, c.M2, c.D2, geometry.R2(), geometry.P2(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
    cv::undistortPoints(raw_left, rect_left, c.M1, c.D1, geometry.R1(), geometry.P1(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
    const auto q = geometry.Project(p);
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR(q->u_right, rect_right[0].x, 1e-4);
    EXPECT_NEAR(q->v_right, rect_right[0].y, 1e-4);
    EXPECT_NEAR(q->u_left, rect_left[0].x, 1e-4);
    EXPECT_NEAR(q->v_left, rect_left[0].y, 1e-4);
  }
}

TEST(RectifiedStereo, RectifyWarpsAPairOfTheRigSize) {
  const Rig rig = DistortedRig();
  const RectifiedStereo geometry(rig);
  cv::Mat left(rig.image_height, rig.image_width, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::Mat right = left.clone();
  cv::Mat left_out, right_out;
  geometry.Rectify(left, right, left_out, right_out);
  EXPECT_EQ(left_out.size(), left.size());
  EXPECT_EQ(right_out.type(), CV_8UC3);
  // rectify_alpha = 0 keeps only valid pixels: the centre is the source colour.
  EXPECT_EQ(right_out.at<cv::Vec3b>(rig.image_height / 2, rig.image_width / 2),
            cv::Vec3b(10, 200, 30));
  cv::Mat wrong(10, 10, CV_8UC3);
  EXPECT_THROW(geometry.Rectify(wrong, wrong, left_out, right_out), std::invalid_argument);
}

TEST(RectifiedStereo, EdgeCases) {
  const Rig rig = DistortedRig();
  const RectifiedStereo geometry(rig);
  // Zero disparity in rectified pixels (after the principal point offset) is infinity.
  const auto far = geometry.Project(Eigen::Vector3d(0, 0, 1e12));
  ASSERT_TRUE(far.has_value());
  EXPECT_NEAR(far->disparity_px(), 0.0, 1e-6);
  EXPECT_EQ(geometry.Triangulate(100, 100, 0.0).status, TriangulationStatus::kParallelRays);
  EXPECT_EQ(geometry.Triangulate(100, 100, -2.0).status, TriangulationStatus::kBehindRig);
  EXPECT_FALSE(geometry.Project(Eigen::Vector3d(0, 0, -3)).has_value());
}

TEST(RectifiedStereo, RefusesLeftCameraOnTheRight) {
  Rig rig;
  rig.calibration = IdealCalibration(rig);
  rig.calibration->T.at<double>(0) = 0.5;
  EXPECT_THROW(RectifiedStereo{rig}, std::invalid_argument);
  Rig no_calibration;
  EXPECT_THROW(RectifiedStereo{no_calibration}, std::invalid_argument);
}

}  // namespace
}  // namespace raven
