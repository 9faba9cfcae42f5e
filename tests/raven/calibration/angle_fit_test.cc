// The least-squares angle fits and eq. 4-1's effective view angles, on data
// with known answers.
#include "raven/calibration/angle_fit.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "raven/core/view_angle_model.h"

namespace raven::calibration {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(FitLinearAngle, RecoversAnExactLine) {
  std::vector<AngleSample> alpha, beta;
  for (int i = 0; i < 20; ++i) {
    const double u = 3.0 + 7.1 * i, v = 118.0 - 5.3 * i;
    alpha.push_back({u, v * 0.5, 0.3521 * u - 27.94});
    beta.push_back({u * 0.5, v, -0.3322 * v + 19.76});
  }
  const LinearAngleFit a = FitLinearAngle(alpha, AngleAxis::kAlpha);
  const LinearAngleFit b = FitLinearAngle(beta, AngleAxis::kBeta);
  EXPECT_NEAR(a.model.slope_deg_per_px, 0.3521, 1e-12);
  EXPECT_NEAR(a.model.intercept_deg, -27.94, 1e-10);
  EXPECT_NEAR(b.model.slope_deg_per_px, -0.3322, 1e-12);
  EXPECT_NEAR(b.model.intercept_deg, 19.76, 1e-10);
  EXPECT_LT(a.rms_deg, 1e-10);
  EXPECT_EQ(a.samples, 20);
}

TEST(FitLinearAngle, IsUnbiasedUnderNoise) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<AngleSample> samples;
  for (int i = 0; i < 2000; ++i) {
    const double u = i % 160;
    samples.push_back({u, 0, 0.35 * u - 28.0 + noise(rng)});
  }
  const LinearAngleFit fit = FitLinearAngle(samples, AngleAxis::kAlpha);
  EXPECT_NEAR(fit.model.slope_deg_per_px, 0.35, 5e-4);
  EXPECT_NEAR(fit.model.intercept_deg, -28.0, 0.02);
  EXPECT_NEAR(fit.rms_deg, 0.05, 0.005);
}

TEST(FitLinearAngle, RefusesDegenerateData) {
  EXPECT_THROW(FitLinearAngle({{1, 2, 3}}, AngleAxis::kAlpha), std::invalid_argument);
  EXPECT_THROW(FitLinearAngle({{5, 2, 3}, {5, 9, 4}}, AngleAxis::kAlpha), std::invalid_argument);
  EXPECT_NO_THROW(FitLinearAngle({{5, 2, 3}, {5, 9, 4}}, AngleAxis::kBeta));
}

TEST(FitPolynomialAngle, RecoversAKnownCubicInNormalisedPixels) {
  const Rig rig;  // 160 x 120
  cv::Mat truth = cv::Mat::zeros(4, 4, CV_64F);
  truth.at<double>(1, 0) = 28.1;
  truth.at<double>(3, 0) = -1.05;
  truth.at<double>(1, 2) = 0.61;
  truth.at<double>(0, 1) = 0.1;
  truth.at<double>(2, 1) = -0.06;
  truth.at<double>(0, 0) = 0.02;
  std::vector<AngleSample> samples;
  for (double u = 0; u < 160; u += 13)
    for (double v = 0; v < 120; v += 17) {
      const Eigen::Vector2d n = NormalisedPixel(rig, u, v);
      samples.push_back({u, v, EvaluatePolynomial(truth, n.x(), n.y())});
    }
  const PolynomialAngleFit fit = FitPolynomialAngle(samples, rig, 3);
  EXPECT_EQ(fit.terms, 10);
  EXPECT_LT(fit.rms_deg, 1e-10);
  ASSERT_EQ(fit.model.coefficients.rows, 4);
  EXPECT_LT(cv::norm(fit.model.coefficients, truth, cv::NORM_INF), 1e-9);
  // Above the total degree every coefficient is exactly zero.
  EXPECT_EQ(fit.model.coefficients.at<double>(3, 1), 0.0);
  EXPECT_EQ(fit.model.coefficients.at<double>(2, 2), 0.0);
}

TEST(FitPolynomialAngle, RefusesTooFewSamplesOrABadDegree) {
  const Rig rig;
  std::vector<AngleSample> nine(9, AngleSample{1, 2, 3});
  EXPECT_THROW(FitPolynomialAngle(nine, rig, 3), std::invalid_argument);
  EXPECT_THROW(FitPolynomialAngle(nine, rig, 0), std::invalid_argument);
  EXPECT_THROW(FitPolynomialAngle(nine, rig, 8), std::invalid_argument);
}

// A line fitted to eq. 3-7 of a known alpha_max: its effective alpha_max
// (eq. 4-1) is close to that alpha_max (not equal: the line is not eq. 3-7,
// so the best eq. 3-7 for the line differs a little from the one behind it).
TEST(EffectiveViewAngles, RecoverTheViewAngleBehindALinearModel) {
  for (double alpha_max : {55.023, 57.0, 40.0}) {
    Rig rig;
    rig.hfov_deg = alpha_max;
    const ViewAngleModel model(rig);
    std::vector<AngleSample> samples;
    for (int u = 0; u < rig.image_width; ++u)
      samples.push_back({static_cast<double>(u), 0, model.AlphaFromColumn(u) / kDeg});
    const LinearAngleFit fit = FitLinearAngle(samples, AngleAxis::kAlpha);
    const double effective = EffectiveAlphaMaxDeg(fit.model, rig.image_width);
    EXPECT_NEAR(effective, alpha_max, 0.1);
    EXPECT_LT(effective, alpha_max);  // the line's edges are short of atan's
    // The effective angle really is the least-squares optimum.
    auto cost = [&](double fov) {
      Rig r = rig;
      r.hfov_deg = fov;
      const ViewAngleModel m(r);
      double ss = 0;
      for (int u = 0; u < rig.image_width; ++u) {
        const double e = m.AlphaFromColumn(u) / kDeg -
                         (fit.model.slope_deg_per_px * u + fit.model.intercept_deg);
        ss += e * e;
      }
      return ss;
    };
    EXPECT_LT(cost(effective), cost(effective + 0.01));
    EXPECT_LT(cost(effective), cost(effective - 0.01));
  }
}

// The finding behind eq. 4-1's 73.610 degrees: the printed eq. 3-12 halves
// tan(beta), so its fitted view angle obeys tan(b_printed / 2) = 2 tan(b / 2)
// exactly; for a line through a 41 degree camera that is 73.55 degrees,
// within 0.06 of the thesis's value.
TEST(EffectiveViewAngles, PrintedEq312ExplainsTheThesisBetaMax) {
  Rig rig;  // vfov 41, the thesis cameras' rating
  const ViewAngleModel model(rig);
  std::vector<AngleSample> samples;
  for (int v = 0; v < rig.image_height; ++v)
    samples.push_back({0, static_cast<double>(v), model.BetaFromRow(v, 0.0) / kDeg});
  const LinearAngleFit fit = FitLinearAngle(samples, AngleAxis::kBeta);
  const double corrected = EffectiveBetaMaxDeg(fit.model, rig.image_height, false);
  const double printed = EffectiveBetaMaxDeg(fit.model, rig.image_height, true);
  EXPECT_NEAR(corrected, 41.0, 0.05);
  EXPECT_NEAR(printed, 2.0 * std::atan(2.0 * std::tan(0.5 * corrected * kDeg)) / kDeg, 1e-6);
  EXPECT_NEAR(printed, 73.610, 0.1);  // the thesis's eq. 4-1
}

}  // namespace
}  // namespace raven::calibration
