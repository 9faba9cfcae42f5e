#include "raven/preprocess/point_refinement.h"

#include <cmath>
#include <string>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "raven/core/cpu_features.h"
#include "raven/preprocess/registration.h"
#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven {
namespace {

// A textured scene seen by a left camera that is only misaligned (no
// parallax): both images sample one continuous texture (random blobs), the
// left one at the positions (shift, roll) maps its pixels to, exactly (an
// image warp would quantise and blur them), so the points' answer has no
// scene or resampling error in it.
struct WarpedPair {
  cv::Mat left, right;
};

WarpedPair Warped(double shift_px, double roll_deg, int width = 160, int height = 120) {
  struct Blob {
    double x, y, inv_two_s2;
    cv::Vec3d colour;
  };
  std::vector<Blob> blobs;
  cv::RNG rng(7);
  const int count = width * height / 25;
  for (int k = 0; k < count; ++k) {
    const double s = rng.uniform(1.2, 3.0);
    blobs.push_back({rng.uniform(-20.0, width + 20.0), rng.uniform(-20.0, height + 20.0),
                     1.0 / (2 * s * s),
                     cv::Vec3d(rng.uniform(-90.0, 90.0), rng.uniform(-90.0, 90.0), rng.uniform(-90.0, 90.0))});
  }
  const auto texture = [&](double x, double y) {
    cv::Vec3d v(128, 128, 128);
    for (const Blob& b : blobs) {
      const double d2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y);
      if (d2 < 100) v += b.colour * std::exp(-d2 * b.inv_two_s2);
    }
    return cv::Vec3b(cv::saturate_cast<uint8_t>(v[0]), cv::saturate_cast<uint8_t>(v[1]),
                     cv::saturate_cast<uint8_t>(v[2]));
  };
  // Left pixel p' shows the right image's point A^-1 (p'), A = LeftFromAligned.
  cv::Matx23d inverse;
  cv::invertAffineTransform(LeftFromAligned(shift_px, roll_deg, cv::Size(width, height)), inverse);
  WarpedPair p{cv::Mat(height, width, CV_8UC3), cv::Mat(height, width, CV_8UC3)};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      p.right.at<cv::Vec3b>(y, x) = texture(x, y);
      const cv::Vec2d q = inverse * cv::Vec3d(x, y, 1);
      p.left.at<cv::Vec3b>(y, x) = texture(q[0], q[1]);
    }
  return p;
}

TEST(PointRefinement, RecoversAnExactMisalignment) {
  for (const auto& [shift, roll] : {std::tuple{0.0, 0.0}, std::tuple{-6.3, 2.8}, std::tuple{4.1, -1.7},
                                    std::tuple{9.5, 0.4}, std::tuple{-9.5, -0.4}}) {
    const WarpedPair p = Warped(shift, roll);
    // The rows around the predicted one searched near its disparity (the
    // default) and over the whole range: a start a pixel out puts the
    // match on a row around the predicted one.
    for (const int around : {7, -1}) {
      SCOPED_TRACE("around_disparity_px " + std::to_string(around));
      PointRefinementOptions o;
      o.around_disparity_px = around;
      PointRefinementWorkspace ws;
      // Start a pixel and a few tenths of a degree out, as the bands do.
      const double start_shift = shift + 0.8, start_roll = roll - 0.3;
      PrepareRegistrationPoints(p.left, p.right, start_roll, o, ws);
      const PointRefinementResult r = RefineRegistrationByPoints(start_shift, start_roll, o, ws);
      ASSERT_TRUE(r.valid) << shift << " " << roll;
      EXPECT_GE(r.inliers, 60) << shift << " " << roll;
      // Without parallax the estimate is limited by the images' 8 bits and
      // the bilinear reads: measured within 0.014 px and 0.008 deg.
      EXPECT_NEAR(r.shift_px, shift, 0.03) << shift << " " << roll;
      EXPECT_NEAR(r.roll_deg, roll, 0.015) << shift << " " << roll;
      EXPECT_LT(r.residual_px, 0.1) << shift << " " << roll;
    }
  }
}

TEST(PointRefinement, PortableAndAvx2KernelsAgree) {
  if (!CpuHasAvx2Fma()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  sim::SimulationOptions so = sim::ScenarioOptions("raven");
  so.aa = 2;
  so.left_misalignment.shift_px = -2.5;
  so.left_misalignment.roll_deg = 1.2;
  const auto pair = sim::RenderStereoFrame(so, 17);
  PointRefinementOptions fast, portable;
  portable.use_avx2 = false;
  PointRefinementWorkspace a, b;
  PrepareRegistrationPoints(pair.left, pair.right, 1.0, fast, a);
  PrepareRegistrationPoints(pair.left, pair.right, 1.0, portable, b);
  EXPECT_TRUE(a.avx2);
  EXPECT_FALSE(b.avx2);
  const PointRefinementResult ra = RefineRegistrationByPoints(-2.0, 1.0, fast, a);
  const PointRefinementResult rb = RefineRegistrationByPoints(-2.0, 1.0, portable, b);
  ASSERT_TRUE(ra.valid);
  ASSERT_TRUE(rb.valid);
  // The same SAD matches (integer sums); the float sums differ only in
  // their rounding.
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t k = 0; k < a.points.size(); ++k) {
    EXPECT_EQ(a.points[k].right, b.points[k].right) << k;
    EXPECT_NEAR(a.points[k].left.x, b.points[k].left.x, 1e-3) << k;
    EXPECT_NEAR(a.points[k].left.y, b.points[k].left.y, 1e-3) << k;
  }
  EXPECT_NEAR(ra.shift_px, rb.shift_px, 1e-3);
  EXPECT_NEAR(ra.roll_deg, rb.roll_deg, 1e-3);
}

TEST(PointRefinement, FlatImagesGiveNoPoints) {
  const cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(80, 120, 160));
  PointRefinementOptions o;
  PointRefinementWorkspace ws;
  PrepareRegistrationPoints(flat, flat, 0.0, o, ws);
  EXPECT_TRUE(ws.candidates.empty());
  const PointRefinementResult r = RefineRegistrationByPoints(0.0, 0.0, o, ws);
  EXPECT_FALSE(r.valid);
  EXPECT_EQ(r.points, 0);
}

TEST(PointRefinement, RejectsBadInput) {
  PointRefinementOptions o;
  PointRefinementWorkspace ws;
  EXPECT_THROW(RefineRegistrationByPoints(0, 0, o, ws), std::invalid_argument);  // not prepared
  const cv::Mat a(120, 160, CV_8UC3, cv::Scalar::all(0)), b(100, 160, CV_8UC3, cv::Scalar::all(0));
  EXPECT_THROW(PrepareRegistrationPoints(a, b, 0, o, ws), std::invalid_argument);
  o.patch_radius = 0;
  EXPECT_THROW(PrepareRegistrationPoints(a, a, 0, o, ws), std::invalid_argument);
}

// Tracking (no bands, each point on its predicted row) from a prior within
// a few tenths of a pixel finds what the full estimate finds.
TEST(TrackRegistration, FromAGoodPriorMatchesTheFullEstimate) {
  const WarpedPair p = Warped(3.2, -2.1);
  RegistrationWorkspace ws;
  RegistrationEstimate tracked;
  TrackRegistration(p.left, p.right, 3.0, -2.0, RegistrationOptions{}, ws, tracked);
  EXPECT_TRUE(tracked.tracked);
  EXPECT_TRUE(tracked.refined);
  EXPECT_TRUE(tracked.strips.empty());
  EXPECT_GT(tracked.confidence, 0.5);
  EXPECT_NEAR(tracked.shift_px, 3.2, 0.03);
  EXPECT_NEAR(tracked.roll_deg, -2.1, 0.02);
  const RegistrationEstimate full = EstimateRegistration(p.left, p.right, RegistrationOptions{}, ws);
  EXPECT_FALSE(full.tracked);
  EXPECT_NEAR(tracked.shift_px, full.shift_px, 0.02);
  EXPECT_NEAR(tracked.roll_deg, full.roll_deg, 0.02);
}

TEST(TrackRegistration, TexturelessPairHasNoConfidence) {
  const cv::Mat flat(120, 160, CV_8UC3, cv::Scalar::all(90));
  RegistrationWorkspace ws;
  RegistrationEstimate e;
  TrackRegistration(flat, flat, 1.0, 0.5, RegistrationOptions{}, ws, e);
  EXPECT_EQ(e.confidence, 0.0);
  EXPECT_EQ(e.shift_px, 0.0);
  EXPECT_EQ(e.roll_deg, 0.0);
}

// A rig knocked out of line: tracking from the old correction finds too
// few points on their predicted rows, the full estimate runs and the
// Registrar resets to the new misalignment.
TEST(Registrar, TracksAndFallsBackWhenTheRigIsKnocked) {
  RegistrarOptions o;
  Registrar reg(o);
  const WarpedPair before = Warped(1.0, 0.5), after = Warped(7.0, -1.5);
  reg.Update(before.left, before.right);
  EXPECT_FALSE(reg.state().frame.tracked);  // the first estimate is a full one
  const RegistrationState& s2 = reg.Update(before.left, before.right);
  EXPECT_TRUE(s2.frame.tracked);
  EXPECT_FALSE(s2.held);
  const RegistrationState& s3 = reg.Update(after.left, after.right);
  EXPECT_FALSE(s3.frame.tracked);  // tracking failed: the full estimate ran
  EXPECT_NEAR(s3.shift_px, 7.0, 0.1);
  EXPECT_NEAR(s3.roll_deg, -1.5, 0.05);
  o.track = false;
  Registrar plain(o);
  plain.Update(before.left, before.right);
  EXPECT_FALSE(plain.Update(before.left, before.right).frame.tracked);
}

}  // namespace
}  // namespace raven
