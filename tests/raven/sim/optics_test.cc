#include "raven/sim/optics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "raven/sim/scenario.h"

namespace raven::sim {
namespace {

struct LensCase {
  std::string name;
  int width, height;
  LensOptions lens;
};

std::vector<LensCase> Lenses() {
  LensOptions ideal;  // 57 x 41 pinhole
  LensOptions raven = ScenarioOptions("raven").right_lens;
  LensOptions hd = ScenarioOptions("hd").right_lens;
  LensOptions wild = raven;  // every OpenCV term in play
  wild.k1 = -0.22;
  wild.k2 = 0.04;
  wild.k3 = 0.01;
  wild.p1 = 0.0015;
  wild.p2 = -0.001;
  LensOptions pincushion;
  pincushion.k1 = 0.12;
  return {{"ideal", 160, 120, ideal},       {"raven", 160, 120, raven}, {"hd", 1280, 720, hd},
          {"all_terms", 333, 217, wild},    {"pincushion", 200, 150, pincushion}};
}

class OpticsTest : public ::testing::TestWithParam<LensCase> {};

// pixel -> ray -> pixel over the whole sensor (corners and edges included,
// on the sub-sample grid the renderer uses) must be exact: the renderer's
// rays and the truth's projections are the two directions of one model.
TEST_P(OpticsTest, PixelRayPixelRoundTripBelowMicroPixel) {
  const LensCase& c = GetParam();
  const CameraIntrinsics k = IntrinsicsFromLens(c.width, c.height, c.lens);
  const int step = c.width > 400 ? 7 : 1;
  double worst = 0;
  for (int y = 0; y < c.height; y += step)
    for (int x = 0; x < c.width; x += step)
      for (const double dx : {-0.5, -1.0 / 6, 1.0 / 6, 0.5})
        for (const double dy : {-0.5, 0.0, 0.5}) {
          const cv::Point2d pixel(x + dx, y + dy);
          const auto n = UnprojectPixel(k, pixel);
          ASSERT_TRUE(n.has_value()) << c.name << " at " << pixel;
          const cv::Point2d back = DistortAndProject(k, *n);
          worst = std::max(worst, cv::norm(back - pixel));
        }
  EXPECT_LT(worst, 1e-6) << c.name;
}

// The lens's view angles are what the centre row and column span.
TEST_P(OpticsTest, ViewAnglesMatchTheLens) {
  const LensCase& c = GetParam();
  const CameraIntrinsics k = IntrinsicsFromLens(c.width, c.height, c.lens);
  // Exact for radial lenses; tangential terms (outside the definition)
  // shift the edges slightly.
  const double tolerance = c.lens.p1 != 0 || c.lens.p2 != 0 ? 0.2 : 1e-9;
  EXPECT_NEAR(HorizontalFovDeg(k), c.lens.hfov_deg, tolerance);
  EXPECT_NEAR(VerticalFovDeg(k), c.lens.vfov_deg, tolerance);
  EXPECT_DOUBLE_EQ(k.cx, 0.5 * (c.width - 1));
  EXPECT_DOUBLE_EQ(k.cy, 0.5 * (c.height - 1));
}

// Our forward model is OpenCV's, so cv::calibrateCamera / stereoCalibrate
// can recover the true optics exactly.
TEST_P(OpticsTest, ForwardModelIsOpenCvProjectPoints) {
  const LensCase& c = GetParam();
  const CameraIntrinsics k = IntrinsicsFromLens(c.width, c.height, c.lens);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 200; ++i) points.push_back({u(rng), 0.7 * u(rng), 1.0});
  std::vector<cv::Point2d> projected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(k.CameraMatrix()),
                    k.DistortionCoeffs(), projected);
  for (size_t i = 0; i < points.size(); ++i) {
    const cv::Point2d ours = DistortAndProject(k, {points[i].x, points[i].y});
    EXPECT_NEAR(ours.x, projected[i].x, 1e-9);
    EXPECT_NEAR(ours.y, projected[i].y, 1e-9);
  }
}

INSTANTIATE_TEST_SUITE_P(Lenses, OpticsTest, ::testing::ValuesIn(Lenses()),
                         [](const auto& info) { return info.param.name; });

TEST(OpticsTest, RavenLensIsBarrelDistortedWithWrongRating) {
  // The thesis's finding (4.5): fewer degrees than rated, and barrel
  // distortion: the corner pixel sees further out than a pinhole would.
  const auto o = ScenarioOptions("raven");
  const CameraIntrinsics k = IntrinsicsFromLens(o.width, o.height, o.right_lens);
  EXPECT_LT(o.right_lens.hfov_deg, o.nominal_hfov_deg);
  const auto corner = UnprojectPixel(k, {-0.5, -0.5});
  ASSERT_TRUE(corner);
  const double pinhole_x = (-0.5 - k.cx) / k.fx;
  EXPECT_LT(corner->x, pinhole_x);
}

TEST(OpticsTest, FoldingDistortionIsRefused) {
  LensOptions lens;
  lens.k1 = -1.5;  // r (1 - 1.5 r^2) turns over inside the image
  EXPECT_THROW(IntrinsicsFromLens(160, 120, lens), std::invalid_argument);
  lens.k1 = 0;
  lens.hfov_deg = 0.5;
  EXPECT_THROW(IntrinsicsFromLens(160, 120, lens), std::invalid_argument);
  EXPECT_THROW(IntrinsicsFromLens(0, 120, LensOptions{}), std::invalid_argument);
}

TEST(MisalignmentTest, ApplyAndRemoveAreInverse) {
  const Misalignment m{1.5, 0.4};
  for (const cv::Point2d p : {cv::Point2d(0, 0), cv::Point2d(159, 119), cv::Point2d(80.3, 7.7)}) {
    const cv::Point2d back = RemoveMisalignment(m, 160, 120, ApplyMisalignment(m, 160, 120, p));
    EXPECT_NEAR(back.x, p.x, 1e-12);
    EXPECT_NEAR(back.y, p.y, 1e-12);
  }
}

// CONTRACT's `raven register` convention: the left-image row that matches
// right-image row r at column c is r + shift_px + tan(roll) (c - (W-1)/2).
// Far points (disparity ~0) seen by identical cameras show it directly.
class MisalignmentConventionTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MisalignmentConventionTest, FarPointsObeyTheRegisterConvention) {
  SimulationOptions o = ScenarioOptions(GetParam());
  const Misalignment m{1.5, 0.4};
  const CameraIntrinsics k = IntrinsicsFromLens(o.width, o.height, o.right_lens);
  const SimCamera right(k, Misalignment{}, {0, 0, 0});
  const SimCamera left(k, m, {-o.baseline_m, 0, 0});
  const double cx = 0.5 * (o.width - 1);
  const double tan_roll = std::tan(m.roll_deg * M_PI / 180.0);
  int checked = 0;
  for (double a = -0.45; a <= 0.45; a += 0.05)
    for (double b = -0.3; b <= 0.3; b += 0.1) {
      const cv::Point3d far(a * 1e9, b * 1e9, 1e9);  // the baseline is invisible from here
      const auto ur = right.Project(far), ul = left.Project(far);
      ASSERT_TRUE(ur && ul);
      if (ur->x < 0 || ur->x > o.width - 1 || ur->y < 0 || ur->y > o.height - 1) continue;
      const double predicted_row = ur->y + m.shift_px + tan_roll * (ur->x - cx);
      // First order: the rotation's second-order terms stay below 0.005 px.
      EXPECT_NEAR(ul->y, predicted_row, 5e-3) << "at right pixel " << *ur;
      ++checked;
    }
  EXPECT_GT(checked, 50);
  // The sign, explicitly: right of centre a positive roll moves the match down.
  const auto ur = right.Project({0.3e9, 0, 1e9}), ul = left.Project({0.3e9, 0, 1e9});
  ASSERT_TRUE(ur && ul);
  EXPECT_GT(ul->y - ur->y, m.shift_px + 0.1);
}

INSTANTIATE_TEST_SUITE_P(Optics, MisalignmentConventionTest, ::testing::Values("ideal", "raven"));

TEST(SimCameraTest, RayAndProjectRoundTripWithMisalignment) {
  const auto o = ScenarioOptions("raven");
  const SimCamera left(IntrinsicsFromLens(o.width, o.height, o.left_lens), o.left_misalignment,
                       {-o.baseline_m, 0, 0});
  for (const cv::Point2d px : {cv::Point2d(-0.5, -0.5), cv::Point2d(80, 60), cv::Point2d(159.5, 119.5)}) {
    const auto ray = left.RayAt(px);
    ASSERT_TRUE(ray);
    const double depth = 7.0;
    const cv::Point3d p(-o.baseline_m + ray->x * depth, ray->y * depth, depth);
    const auto back = left.Project(p);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->x, px.x, 1e-6);
    EXPECT_NEAR(back->y, px.y, 1e-6);
  }
  EXPECT_FALSE(left.Project({0, 0, -1}).has_value());
}

}  // namespace
}  // namespace raven::sim

namespace raven::sim {
namespace {

// A yawed camera: its rays turn about the vertical axis, so a point's
// projection and the ray back through it agree, and the disparity of a far
// point shrinks by f tan(yaw).
TEST(OpticsTest, YawTurnsTheCameraAboutTheVerticalAxis) {
  const CameraIntrinsics k = IntrinsicsFromLens(160, 120, LensOptions{});
  Misalignment m;
  m.yaw_deg = 1.5;
  const SimCamera turned(k, m, {-0.5, 0, 0}), straight(k, Misalignment{}, {-0.5, 0, 0});
  for (const cv::Point3d p : {cv::Point3d(1.0, 0.5, 12.0), cv::Point3d(-3, -1, 7), cv::Point3d(0, 0, 40)}) {
    const auto pixel = turned.Project(p);
    ASSERT_TRUE(pixel);
    const auto ray = turned.RayAt(*pixel);
    ASSERT_TRUE(ray);
    const double z = p.z;
    EXPECT_NEAR(ray->x, (p.x + 0.5) / z, 1e-9);
    EXPECT_NEAR(ray->y, p.y / z, 1e-9);
  }
  const cv::Point3d far(0, 0, 1e6);
  const double shrink = straight.Project(far)->x - turned.Project(far)->x;
  EXPECT_NEAR(shrink, k.fx * std::tan(1.5 * M_PI / 180), 1e-3);
  m.yaw_deg = 11;
  EXPECT_NE(m.Check(), "");
}

}  // namespace
}  // namespace raven::sim
