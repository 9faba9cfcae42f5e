#include "raven/core/view_angle_model.h"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "geometry_matchers.h"

namespace raven {
namespace {

using raven::testing::PointNearRelative;
constexpr double kDeg = std::numbers::pi / 180.0;

Rig ThesisRig() {
  Rig rig;  // 160x120, 57 x 41 degrees, 0.5 m
  return rig;
}

Rig CorrectedRig() {
  Rig rig = ThesisRig();
  // A corrective model in the spirit of Figures 4.12-4.13.
  rig.alpha_model = LinearAngleModel{55.0 / 160.0, -27.4};
  rig.beta_model = LinearAngleModel{-42.0 / 120.0, 20.8};
  return rig;
}

struct Case {
  std::string name;
  Rig rig;
};

class RoundTrip : public ::testing::TestWithParam<Case> {};

// Project -> triangulate over the whole field of view, near to far.
TEST_P(RoundTrip, ProjectThenTriangulateRecoversThePoint) {
  const ViewAngleModel model(GetParam().rig);
  const Rig& rig = GetParam().rig;
  int checked = 0;
  for (double u = 0; u <= rig.image_width - 1; u += 7.5) {
    for (double v = 0; v <= rig.image_height - 1; v += 5.5) {
      for (double z : {0.5, 1.7, 3.0, 10.0, 41.0, 60.0, 300.0}) {
        // A point on the right camera's ray through (u, v) at depth z.
        const double alpha = model.AlphaFromColumn(u);
        const double beta = model.BetaFromRow(v, alpha);
        const Eigen::Vector3d p(z * std::tan(alpha), z * std::tan(beta) / std::cos(alpha), z);
        const auto projection = model.Project(p);
        ASSERT_TRUE(projection.has_value());
        EXPECT_NEAR(projection->u_right, u, 1e-9);
        EXPECT_NEAR(projection->v_right, v, 1e-9);
        const Triangulation t = model.TriangulatePixel(projection->u_right, projection->v_right,
                                                       projection->disparity_px());
        ASSERT_EQ(t.status, TriangulationStatus::kOk);
        EXPECT_THAT(t.point_m, PointNearRelative(p, 1e-9)) << "u=" << u << " v=" << v;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

INSTANTIATE_TEST_SUITE_P(Models, RoundTrip,
                         ::testing::Values(Case{"Ideal", ThesisRig()},
                                           Case{"CorrectiveModels", CorrectedRig()}),
                         [](const auto& info) { return info.param.name; });

TEST(ViewAngleModel, AlphaSpansTheHorizontalViewAngle) {
  const ViewAngleModel model(ThesisRig());
  // Pixel edges k = 0 and k = n (eq. 3-7) are u = -1/2 and u = n - 1/2.
  EXPECT_NEAR(model.AlphaFromColumn(-0.5), -28.5 * kDeg, 1e-12);
  EXPECT_NEAR(model.AlphaFromColumn(159.5), 28.5 * kDeg, 1e-12);
  EXPECT_NEAR(model.AlphaFromColumn(79.5), 0.0, 1e-15);
}

TEST(ViewAngleModel, BetaAtTheTopEdgeIsHalfBetaMax) {
  // eq. 3-12 must reproduce eq. 3-11 at the image's top edge (j = 0).
  const ViewAngleModel model(ThesisRig());
  for (double alpha : {0.0, 0.1, -0.3, 0.49}) {
    EXPECT_NEAR(model.BetaFromRow(-0.5, alpha), 0.5 * model.BetaMax(alpha), 1e-12);
    EXPECT_NEAR(model.BetaFromRow(119.5, alpha), -0.5 * model.BetaMax(alpha), 1e-12);
  }
  EXPECT_NEAR(model.BetaMax(0), 41.0 * kDeg, 1e-12);
}

TEST(ViewAngleModel, PrintedEq312HalvesTanBetaWhichExplainsEq41) {
  const ViewAngleModel model(ThesisRig());
  for (double v : {0.0, 17.0, 80.0, 119.0}) {
    EXPECT_NEAR(std::tan(model.BetaFromRowAsPrinted(v, 0.2)),
                0.5 * std::tan(model.BetaFromRow(v, 0.2)), 1e-12);
  }
  // A vertical view angle that compensates the halving: 2 atan(2 tan(41/2)).
  const double compensating_deg = 2.0 * std::atan(2.0 * std::tan(20.5 * kDeg)) / kDeg;
  EXPECT_NEAR(compensating_deg, 73.610, 0.05);  // eq. 4-1's "effective" beta_max(0)
}

// The ideal model is a pinhole camera: eq. 3-19 must agree with the
// textbook z = f s / d and with OpenCV's triangulation.
TEST(ViewAngleModel, Eq319AgreesWithPinholeTriangulation) {
  const Rig rig = ThesisRig();
  const ViewAngleModel model(rig);
  const double fx = 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * kDeg);
  const double fy = 0.5 * rig.image_height / std::tan(0.5 * rig.vfov_deg * kDeg);
  const double cx = 0.5 * (rig.image_width - 1), cy = 0.5 * (rig.image_height - 1);
  const cv::Matx33d K(fx, 0, cx, 0, fy, cy, 0, 0, 1);
  // OpenCV camera axes (y down); right camera at the origin, left at x = -s.
  cv::Matx34d P_right(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0);
  cv::Matx34d P_left(1, 0, 0, rig.baseline_m, 0, 1, 0, 0, 0, 0, 1, 0);
  P_right = K * P_right;
  P_left = K * P_left;

  std::mt19937 rng(7);
  std::uniform_real_distribution<double> col(0, rig.image_width - 1), row(0, rig.image_height - 1),
      disparity(0.2, 40);
  for (int i = 0; i < 500; ++i) {
    const double u = col(rng), v = row(rng), d = disparity(rng);
    const Triangulation t = model.TriangulatePixel(u, v, d);
    ASSERT_EQ(t.status, TriangulationStatus::kOk);
    const double z = fx * rig.baseline_m / d;
    const Eigen::Vector3d pinhole((u - cx) * z / fx, -(v - cy) * z / fy, z);
    EXPECT_THAT(t.point_m, PointNearRelative(pinhole, 1e-12));

    cv::Mat right_pt = (cv::Mat_<double>(2, 1) << u, v);
    cv::Mat left_pt = (cv::Mat_<double>(2, 1) << u + d, v);
    cv::Mat X;
    cv::triangulatePoints(cv::Mat(P_right), cv::Mat(P_left), right_pt, left_pt, X);
    const double w = X.at<double>(3);
    const Eigen::Vector3d opencv(X.at<double>(0) / w, -X.at<double>(1) / w, X.at<double>(2) / w);
    EXPECT_THAT(t.point_m, PointNearRelative(opencv, 1e-8));
  }
}

// The tangent form we evaluate equals the printed cot form of eq. 3-19.
TEST(ViewAngleModel, TangentFormEqualsPrintedEq319) {
  const ViewAngleModel model(ThesisRig());
  const double s = ThesisRig().baseline_m;
  for (auto [a1, a2, b1] : {std::tuple{0.1, 0.12, 0.05}, std::tuple{-0.3, -0.28, -0.1},
                            std::tuple{0.4, 0.41, 0.2}}) {
    const double c1 = 1 / std::tan(a1), c2 = 1 / std::tan(a2);
    const double x = s * c2 / (c1 - c2);
    const double y = s * std::tan(b1) * c2 / std::sin(a1) / (c1 - c2);
    const double z = s * c2 * c1 / (c1 - c2);
    const Triangulation t = model.Triangulate(a1, a2, b1);
    ASSERT_EQ(t.status, TriangulationStatus::kOk);
    EXPECT_THAT(t.point_m, PointNearRelative(Eigen::Vector3d(x, y, z), 1e-12));
  }
}

// The pixel form without calibrated corrections needs no trigonometric
// call (eqs. 3-7 and 3-12 give eq. 3-19's tangents directly): the same
// point as the angle form, over the whole image, near to far.
TEST(ViewAngleModel, PixelFormWithoutCorrectionsEqualsTheAngleForm) {
  const ViewAngleModel model(ThesisRig());
  int checked = 0;
  for (double u = -0.5; u < 160; u += 7.3) {
    for (double v = -0.5; v < 120; v += 5.9) {
      for (const double d : {0.3, 1.0, 4.7, 25.0}) {
        const double a1 = model.AlphaAt(u, v, d), a2 = model.AlphaAt(u + d, v, d);
        const Triangulation expected = model.Triangulate(a1, a2, model.BetaAt(u, v, d));
        const Triangulation t = model.TriangulatePixel(u, v, d);
        ASSERT_EQ(t.status, expected.status);
        EXPECT_THAT(t.point_m, PointNearRelative(expected.point_m, 1e-12)) << u << " " << v << " " << d;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(ViewAngleModel, CentreColumnHasNoCotSingularity) {
  const ViewAngleModel model(ThesisRig());
  const Triangulation t = model.TriangulatePixel(79.5, 59.5, 2.0);  // alpha1 = 0 exactly
  ASSERT_EQ(t.status, TriangulationStatus::kOk);
  EXPECT_NEAR(t.point_m.x(), 0.0, 1e-15);
  EXPECT_TRUE(t.point_m.allFinite());
}

TEST(ViewAngleModel, ZeroDisparityIsParallelRays) {
  const ViewAngleModel model(ThesisRig());
  EXPECT_EQ(model.TriangulatePixel(40, 60, 0.0).status, TriangulationStatus::kParallelRays);
  EXPECT_EQ(model.Triangulate(0.2, 0.2, 0.0).status, TriangulationStatus::kParallelRays);
}

TEST(ViewAngleModel, NegativeDisparityIsBehindTheRig) {
  const ViewAngleModel model(ThesisRig());
  EXPECT_EQ(model.TriangulatePixel(40, 60, -1.0).status, TriangulationStatus::kBehindRig);
  EXPECT_EQ(model.Triangulate(0.2, 0.1, 0.0).status, TriangulationStatus::kBehindRig);
}

TEST(ViewAngleModel, PointBehindTheRigDoesNotProject) {
  const ViewAngleModel model(ThesisRig());
  EXPECT_FALSE(model.Project(Eigen::Vector3d(0.3, 0.2, -5.0)).has_value());
  EXPECT_FALSE(model.Project(Eigen::Vector3d(0.3, 0.2, 0.0)).has_value());
  EXPECT_FALSE(model.Project(Eigen::Vector3d(NAN, 0.2, 3.0)).has_value());
}

TEST(ViewAngleModel, IdealRowsAreEpipolar) {
  // Identical parallel cameras: a point has the same row in both images.
  const ViewAngleModel model(ThesisRig());
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(2.5, 0.6, 41), Eigen::Vector3d(-1, -1.5, 4),
                                  Eigen::Vector3d(0.2, 1.0, 2)}) {
    const auto q = model.Project(p);
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR(q->v_left, q->v_right, 1e-9);
    EXPECT_GT(q->disparity_px(), 0.0);
  }
}

// ---- The extensions: polynomial and range-dependent corrective models ----

// A cubic alpha and beta in the normalised pixel coordinates that couple
// rows and columns the way barrel distortion does (4.5.1's non-linear model).
Rig PolynomialRig() {
  Rig rig = ThesisRig();
  cv::Mat a = cv::Mat::zeros(4, 3, CV_64F), b = cv::Mat::zeros(3, 4, CV_64F);
  a.at<double>(1, 0) = 27.0;   // un
  a.at<double>(3, 0) = 1.2;    // un^3: wider at the edges (barrel)
  a.at<double>(1, 2) = 0.9;    // un vn^2: columns bend at the top and bottom
  a.at<double>(0, 1) = 0.05;   // a slight tilt
  b.at<double>(0, 1) = -19.5;  // vn (rows grow downward)
  b.at<double>(0, 3) = -0.8;
  b.at<double>(2, 1) = -0.7;   // un^2 vn
  b.at<double>(0, 0) = 0.1;
  rig.alpha_poly = PolynomialAngleModel{a};
  rig.beta_poly = PolynomialAngleModel{b};
  return rig;
}

Rig RangeBandRig() {
  Rig rig = CorrectedRig();
  rig.range_models = {RangeBandModel{0.0, 20.0, {0.345, -27.45}, {-0.34, 20.2}},
                      RangeBandModel{20.0, 40.0, {0.343, -27.3}, {-0.35, 20.6}},
                      RangeBandModel{40.0, 1e9, {0.341, -27.2}, {-0.345, 20.5}}};
  return rig;
}

class GeneralRoundTrip : public ::testing::TestWithParam<Case> {};

// Point -> Project -> TriangulatePixel recovers the point over the whole
// field of view for every model kind; and the projected pixel's angles are
// the point's angles.
TEST_P(GeneralRoundTrip, ProjectThenTriangulateRecoversThePoint) {
  const Rig& rig = GetParam().rig;
  const ViewAngleModel model(rig);
  int checked = 0;
  for (double a = -0.42; a <= 0.42; a += 0.06) {
    for (double b = -0.3; b <= 0.3; b += 0.05) {
      for (double z : {0.7, 1.5, 2.2, 3.0, 10.0, 60.0}) {
        const Eigen::Vector3d p(z * std::tan(a), z * std::tan(b), z);
        const auto q = model.Project(p);
        ASSERT_TRUE(q.has_value()) << p.transpose();
        const Triangulation t = model.TriangulatePixel(q->u_right, q->v_right, q->disparity_px());
        ASSERT_EQ(t.status, TriangulationStatus::kOk);
        EXPECT_THAT(t.point_m, PointNearRelative(p, 1e-8)) << "a=" << a << " b=" << b;
        EXPECT_NEAR(model.AlphaAt(q->u_right, q->v_right, q->disparity_px()), std::atan2(p.x(), z),
                    1e-10);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 500);
}

// Every triangulated point of a pixel lies on that pixel's right ray, at
// its z: what depth mapping relies on to put a window's edges at the
// centre's depth without triangulating them.
TEST_P(GeneralRoundTrip, TriangulatedPointsLieOnTheRightRay) {
  const ViewAngleModel model(GetParam().rig);
  int checked = 0;
  for (double u = 0; u <= 159; u += 7.3)
    for (double v = 0; v <= 119; v += 6.1)
      for (double d : {0.4, 1.0, 3.7, 12.5, 30.0}) {
        const Triangulation t = model.TriangulatePixel(u, v, d);
        if (t.status != TriangulationStatus::kOk) continue;
        const std::optional<Eigen::Vector3d> ray = model.RightRay(u, v, d);
        ASSERT_TRUE(ray.has_value()) << u << " " << v << " " << d;
        EXPECT_EQ(ray->z(), 1.0);
        EXPECT_THAT(Eigen::Vector3d(*ray * t.point_m.z()), PointNearRelative(t.point_m, 1e-12))
            << "u=" << u << " v=" << v << " d=" << d;
        ++checked;
      }
  EXPECT_GT(checked, 1000);
}

INSTANTIATE_TEST_SUITE_P(Models, GeneralRoundTrip,
                         ::testing::Values(Case{"Ideal", ThesisRig()},
                                           Case{"CorrectiveModels", CorrectedRig()},
                                           Case{"Polynomial", PolynomialRig()},
                                           Case{"RangeBands", RangeBandRig()}),
                         [](const auto& info) { return info.param.name; });

TEST(ViewAngleModel, GeneralAnglesEqualTheLinearFormsWithoutExtensions) {
  for (const Rig& rig : {ThesisRig(), CorrectedRig()}) {
    const ViewAngleModel model(rig);
    for (double u : {0.0, 33.3, 159.0})
      for (double v : {0.0, 71.2, 119.0}) {
        EXPECT_EQ(model.AlphaAt(u, v, 5.0), model.AlphaFromColumn(u));
        EXPECT_EQ(model.BetaAt(u, v, 5.0), model.BetaFromRow(v, model.AlphaFromColumn(u)));
      }
  }
}

TEST(ViewAngleModel, PolynomialIsEvaluatedInNormalisedPixels) {
  const Rig rig = PolynomialRig();
  const ViewAngleModel model(rig);
  // Image centre: un = vn = 0, only the constant terms remain.
  EXPECT_NEAR(model.AlphaAt(79.5, 59.5, 3.0), 0.0, 1e-15);
  EXPECT_NEAR(model.BetaAt(79.5, 59.5, 3.0), 0.1 * kDeg, 1e-15);
  // Right edge of the centre row's last pixel: un = 1.
  EXPECT_NEAR(model.AlphaAt(159.5, 59.5, 3.0), (27.0 + 1.2) * kDeg, 1e-12);
  // Top edge, un = 0.5: beta = 0.1 + 19.5 + 0.8 + 0.7 * 0.25.
  EXPECT_NEAR(model.BetaAt(119.5, -0.5, 3.0), (0.1 + 19.5 + 0.8 + 0.175) * kDeg, 1e-12);
  EXPECT_NEAR(EvaluatePolynomial(rig.alpha_poly->coefficients, 0.5, -0.5),
              27.0 * 0.5 + 1.2 * 0.125 + 0.9 * 0.5 * 0.25 - 0.05 * 0.5, 1e-12);
}

TEST(ViewAngleModel, RangeBandIsChosenByDisparity) {
  const Rig rig = RangeBandRig();
  const ViewAngleModel model(rig);
  EXPECT_NEAR(model.AlphaAt(100, 50, 10.0), (0.345 * 100 - 27.45) * kDeg, 1e-12);
  EXPECT_NEAR(model.AlphaAt(100, 50, 20.0), (0.343 * 100 - 27.3) * kDeg, 1e-12);  // [min, max)
  EXPECT_NEAR(model.BetaAt(100, 50, 55.0), (-0.345 * 50 + 20.5) * kDeg, 1e-12);
  // Outside every band: the nearest.
  EXPECT_EQ(SelectRangeBand(rig.range_models, -3.0), &rig.range_models[0]);
  Rig gap = rig;
  gap.range_models = {RangeBandModel{10, 20, {0.3, -24}, {-0.3, 18}},
                      RangeBandModel{30, 40, {0.31, -24}, {-0.3, 18}}};
  EXPECT_EQ(SelectRangeBand(gap.range_models, 24.0), &gap.range_models[0]);
  EXPECT_EQ(SelectRangeBand(gap.range_models, 26.0), &gap.range_models[1]);
  EXPECT_EQ(SelectRangeBand({}, 26.0), nullptr);
}

TEST(ViewAngleModel, RefusesABadRig) {
  Rig rig;
  rig.baseline_m = 0;
  EXPECT_THROW(ViewAngleModel{rig}, std::invalid_argument);
}

}  // namespace
}  // namespace raven
