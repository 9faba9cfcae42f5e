// The cross-hair procedure: fits with known answers on projected targets,
// and end to end on the simulator's 60-target set (thesis 4.5, Table 4.1).
#include "raven/calibration/crosshair_calibration.h"

#include <cmath>

#include <gtest/gtest.h>

#include "raven/core/view_angle_model.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"
#include "synthetic_targets.h"

namespace raven::calibration {
namespace {

using testing::SamplesFromModel;
using testing::SamplesFromOpenCv;
using testing::ThesisTargetGrid;

Rig LinearRig() {
  Rig rig;
  rig.alpha_model = LinearAngleModel{0.3524, -28.0};
  rig.beta_model = LinearAngleModel{-0.3322, 19.75};
  return rig;
}

TEST(FitCrosshairModels, RecoversTheLinearModelsThatMadeTheData) {
  const Rig truth = LinearRig();
  const auto samples = SamplesFromModel(truth, ThesisTargetGrid());
  ASSERT_EQ(samples.size(), 60u);
  const CrosshairModels m = FitCrosshairModels(Rig{}, samples);
  EXPECT_NEAR(m.alpha_linear.model.slope_deg_per_px, 0.3524, 1e-10);
  EXPECT_NEAR(m.alpha_linear.model.intercept_deg, -28.0, 1e-8);
  EXPECT_NEAR(m.beta_linear.model.slope_deg_per_px, -0.3322, 1e-10);
  EXPECT_NEAR(m.beta_linear.model.intercept_deg, 19.75, 1e-8);
  EXPECT_EQ(m.alpha_linear.samples, 120);  // both cameras pooled
  EXPECT_EQ(m.beta_linear.samples, 60);    // right camera only
  // Ranged with the fitted rig, the targets come back exactly.
  const auto geometry = MakeStereoGeometry(RigWithModel(Rig{}, m, CrosshairModel::kLinear));
  const RelativeErrors e = MeasureRelativeErrors(samples, GeometryRanger(*geometry));
  EXPECT_EQ(e.targets, 60);
  EXPECT_LT(e.x + e.y + e.z, 1e-9);
  // Ranged with the nominal 57 x 41 model they do not.
  const auto nominal = MakeStereoGeometry(Rig{});
  EXPECT_GT(MeasureRelativeErrors(samples, GeometryRanger(*nominal)).z, 0.01);
}

TEST(FitCrosshairModels, RecoversAPolynomialCamera) {
  Rig truth;
  cv::Mat a = cv::Mat::zeros(4, 4, CV_64F), b = cv::Mat::zeros(4, 4, CV_64F);
  a.at<double>(1, 0) = 28.5;
  a.at<double>(3, 0) = -1.06;
  a.at<double>(1, 2) = 0.62;
  b.at<double>(0, 1) = -20.4;
  b.at<double>(0, 3) = 0.36;
  b.at<double>(2, 1) = 1.5;
  truth.alpha_poly = PolynomialAngleModel{a};
  truth.beta_poly = PolynomialAngleModel{b};
  const auto samples = SamplesFromModel(truth, ThesisTargetGrid());
  const CrosshairModels m = FitCrosshairModels(Rig{}, samples);
  EXPECT_LT(cv::norm(m.alpha_poly.model.coefficients, a, cv::NORM_INF), 1e-7);
  EXPECT_LT(cv::norm(m.beta_poly.model.coefficients, b, cv::NORM_INF), 1e-7);
  const auto poly = MakeStereoGeometry(RigWithModel(Rig{}, m, CrosshairModel::kPolynomial));
  const RelativeErrors e = MeasureRelativeErrors(samples, GeometryRanger(*poly));
  EXPECT_LT(std::max({e.x, e.y, e.z}), 1e-7);
  // The linear fit of a curved camera leaves errors: the polynomial's reason to be.
  const auto linear = MakeStereoGeometry(RigWithModel(Rig{}, m, CrosshairModel::kLinear));
  EXPECT_GT(MeasureRelativeErrors(samples, GeometryRanger(*linear)).z, 100 * e.z + 1e-4);
}

TEST(FitCrosshairModels, RangeBandsFollowDisparity) {
  // Near targets (1.5, 2 m) seen through one linear camera, far ones (2.5,
  // 3 m) through another: two bands must recover both.
  Rig near = LinearRig(), far = LinearRig();
  far.alpha_model = LinearAngleModel{0.3490, -27.7};
  far.beta_model = LinearAngleModel{-0.3350, 19.9};
  std::vector<Eigen::Vector3d> near_points, far_points;
  for (const Eigen::Vector3d& p : ThesisTargetGrid()) (p.z() < 2.2 ? near_points : far_points).push_back(p);
  auto samples = SamplesFromModel(near, near_points);
  for (const CrosshairSample& s : SamplesFromModel(far, far_points)) samples.push_back(s);
  CrosshairFitOptions o;
  o.range_bands = 2;
  const CrosshairModels m = FitCrosshairModels(Rig{}, samples, o);
  ASSERT_EQ(m.range_bands.size(), 2u);
  EXPECT_EQ(m.range_bands[0].min_disparity_px, 0.0);
  EXPECT_NEAR(m.range_bands[0].alpha.slope_deg_per_px, 0.3490, 1e-9);  // small disparity: far
  EXPECT_NEAR(m.range_bands[1].alpha.slope_deg_per_px, 0.3524, 1e-9);
  EXPECT_NEAR(m.range_bands[1].beta.intercept_deg, 19.75, 1e-7);
  EXPECT_EQ(m.range_bands[1].max_disparity_px, 160.0);
  const auto banded = MakeStereoGeometry(RigWithModel(Rig{}, m, CrosshairModel::kRangeBands));
  const RelativeErrors e = MeasureRelativeErrors(samples, GeometryRanger(*banded));
  EXPECT_LT(std::max({e.x, e.y, e.z}), 1e-9);
}

TEST(CalibrateFromKnownPoints, RecoversADistortedOpenCvCamera) {
  const cv::Matx33d k(160.8, 0, 79.5, 0, 168.6, 59.5, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.17, 0.025, 0, 0, 0);
  const auto samples = SamplesFromOpenCv(k, d, 0.5, ThesisTargetGrid());
  const KnownPointsCalibration c = CalibrateFromKnownPoints(Rig{}, samples);
  EXPECT_LT(c.rms_px, 1e-3);
  EXPECT_NEAR(c.calibration.M2.at<double>(0, 0), 160.8, 0.05);
  EXPECT_NEAR(c.calibration.D2.at<double>(0), -0.17, 0.005);
  EXPECT_NEAR(c.calibration.T.at<double>(0), -0.5, 1e-3);  // camera 1 = left at x = -s
  Rig rig;
  rig.calibration = c.calibration;
  const auto geometry = MakeStereoGeometry(rig);
  const RelativeErrors e = MeasureRelativeErrors(samples, GeometryRanger(*geometry));
  EXPECT_LT(std::max({e.x, e.y, e.z}), 1e-4);
  EXPECT_THROW(CalibrateFromKnownPoints(Rig{}, {samples.begin(), samples.begin() + 11}),
               std::invalid_argument);
}

TEST(RangeRawMatch, RectifiedPathRangesRawPixels) {
  // A rig whose M1..T are the true cameras: raw pixels range exactly.
  const cv::Matx33d k(160.8, 0, 79.5, 0, 168.6, 59.5, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.17, 0.025, 0, 0, 0);
  Rig rig;
  OpenCvCalibration c;
  c.M1 = cv::Mat(k).clone();
  c.M2 = cv::Mat(k).clone();
  c.D1 = d.clone();
  c.D2 = d.clone();
  c.R = cv::Mat::eye(3, 3, CV_64F);
  c.T = (cv::Mat_<double>(3, 1) << -0.5, 0, 0);
  rig.calibration = c;
  const auto geometry = MakeStereoGeometry(rig);
  for (const CrosshairSample& s : SamplesFromOpenCv(k, d, 0.5, ThesisTargetGrid())) {
    const Triangulation t = RangeRawMatch(*geometry, s.right_px, s.left_px);
    ASSERT_EQ(t.status, TriangulationStatus::kOk);
    EXPECT_LT((t.point_m - s.position_m).norm(), 1e-6 * s.position_m.norm());
  }
}

TEST(CrosshairOptions, CheckNamesTheField) {
  CrosshairFitOptions f;
  f.polynomial_degree = 9;
  EXPECT_NE(f.Check().find("polynomial_degree"), std::string::npos);
  CrosshairSequenceOptions s;
  s.search_radius_fraction = -1;
  EXPECT_NE(s.Check().find("search_radius_fraction"), std::string::npos);
  EXPECT_THROW(FitCrosshairModels(Rig{}, {}), std::invalid_argument);
}

// ---- End to end on the simulator's cross-hair set (raven optics) --------

class SimulatedCrosshairSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // The crosshair scenario as `raven simulate --scenario crosshair` renders
    // it; under the sanitizers with 2 x 2 instead of 3 x 3 samples per pixel
    // (the simulator is instrumented too; the goals hold at 1 x 1 as well).
    sim::SimulationOptions options = sim::ScenarioOptions("crosshair");
#if defined(__SANITIZE_ADDRESS__)
    options.aa = 2;
#endif
    sim::Simulator simulator(options);
    rig_ = new Rig(simulator.NominalRig());
    samples_ = new std::vector<CrosshairSample>();
    sim::RenderedStereoFrame frame;
    for (int f = 0; f < simulator.frame_count(); ++f) {
      simulator.Render(f, &frame);
      const sim::CrosshairTarget target = sim::CrosshairTargetForFrame(options, f);
      const Eigen::Vector3d p(target.centre_in_rig_m.x, target.centre_in_rig_m.y,
                              target.centre_in_rig_m.z);
      std::string why;
      auto sample = ExtractCrosshairSample(*rig_, frame.left, frame.right, p, {}, &why);
      if (!sample) {
        ADD_FAILURE() << "frame " << f << ": " << why;
        continue;
      }
      // How far the extraction lands from the true projection.
      const auto truth_right = simulator.right_camera().Project(target.centre_in_rig_m);
      max_extraction_error_px_ =
          std::max(max_extraction_error_px_, std::hypot(sample->right_px.x - truth_right->x,
                                                        sample->right_px.y - truth_right->y));
      sample->frame = f;
      samples_->push_back(*sample);
    }
  }
  static void TearDownTestSuite() {
    delete rig_;
    delete samples_;
  }
  static Rig* rig_;
  static std::vector<CrosshairSample>* samples_;
  static double max_extraction_error_px_;
};

Rig* SimulatedCrosshairSet::rig_ = nullptr;
std::vector<CrosshairSample>* SimulatedCrosshairSet::samples_ = nullptr;
double SimulatedCrosshairSet::max_extraction_error_px_ = 0;

TEST_F(SimulatedCrosshairSet, EveryTargetIsFoundToAFractionOfAPixel) {
  EXPECT_EQ(samples_->size(), 60u);
  EXPECT_LT(max_extraction_error_px_, 0.35);
}

TEST_F(SimulatedCrosshairSet, CorrectionMeetsTheOnePercentGoal) {
  CrosshairCalibrationOptions o;  // polynomial, the default
  const CrosshairCalibrationResult r = CalibrateCrosshair(*rig_, *samples_, o);
  EXPECT_EQ(r.after.targets, 60);
  // The nominal 57 x 41 pinhole ranges the distorted 55 x 40 cameras badly in z.
  EXPECT_GT(r.before.z, 0.03);
  EXPECT_LE(r.after.x, 0.01);
  EXPECT_LE(r.after.y, 0.01);
  EXPECT_LE(r.after.z, 0.01);
  EXPECT_LT(r.after.z, 0.25 * r.before.z);
  // eq. 4-1 on the simulated cameras: close to their true 55 x 40 degrees,
  // and the printed eq. 3-12's doubling of tan(beta/2).
  EXPECT_NEAR(r.models.effective_alpha_max_deg, 55.0, 1.0);
  EXPECT_NEAR(r.models.effective_beta_max_deg, 40.0, 1.5);
  const double doubled = 2.0 * std::atan(2.0 * std::tan(0.5 * r.models.effective_beta_max_deg *
                                                        M_PI / 180)) * 180 / M_PI;
  EXPECT_NEAR(r.models.effective_beta_max_printed_deg, doubled, 0.05);
  // The written rig carries the CONTRACT's linear models and the polynomial.
  EXPECT_TRUE(r.rig.alpha_model && r.rig.beta_model && r.rig.alpha_poly && r.rig.beta_poly);
}

TEST_F(SimulatedCrosshairSet, ThesisLinearModelImprovesZ) {
  CrosshairCalibrationOptions o;
  o.model = CrosshairModel::kLinear;
  const CrosshairCalibrationResult r = CalibrateCrosshair(*rig_, *samples_, o);
  EXPECT_LT(r.after.z, 0.5 * r.before.z);
  EXPECT_LT(r.after.x, 0.01);
  EXPECT_LT(r.after.y, 0.01);
  EXPECT_FALSE(r.rig.alpha_poly.has_value());
}

TEST_F(SimulatedCrosshairSet, OpenCvModelFromTheTargetsMeetsTheHalfPercentGoal) {
  CrosshairCalibrationOptions o;
  o.model = CrosshairModel::kOpenCv;
  const CrosshairCalibrationResult r = CalibrateCrosshair(*rig_, *samples_, o);
  ASSERT_TRUE(r.opencv.has_value());
  EXPECT_LT(r.opencv->rms_px, 0.3);
  EXPECT_LE(r.after.x, 0.005);
  EXPECT_LE(r.after.y, 0.005);
  EXPECT_LE(r.after.z, 0.005);
  ASSERT_TRUE(r.rig.calibration.has_value());
  EXPECT_NEAR(r.rig.calibration->D2.at<double>(0), -0.17, 0.05);  // the simulator's k1
}

}  // namespace
}  // namespace raven::calibration
