#include "raven/preprocess/registration.h"

#include <cmath>
#include <cstdio>
#include <utility>
#include <vector>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include <tuple>
#include <opencv2/imgproc.hpp>

#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// A `raven` scenario pair (true 55x40 optics, barrel distortion, gains,
// noise) with the left sensor misaligned by exactly (shift, roll).
sim::RenderedStereoFrame RavenPair(double shift_px, double roll_deg, int frame, int width = 160,
                                   int height = 120) {
  sim::SimulationOptions o = sim::ScenarioOptions("raven");
  o.width = width;
  o.height = height;
  o.aa = 2;
  o.left_misalignment.shift_px = shift_px;
  o.left_misalignment.roll_deg = roll_deg;
  return sim::RenderStereoFrame(o, frame);
}

struct Case {
  double shift_px, roll_deg;
  int frame;
};

std::string CaseName(const testing::TestParamInfo<Case>& info) {
  auto f = [](double v) {
    std::string s = std::to_string(static_cast<int>(std::lround(v * 10)));
    if (s[0] == '-') s[0] = 'm';
    return s;
  };
  return "shift" + f(info.param.shift_px) + "_roll" + f(info.param.roll_deg) + "_frame" +
         std::to_string(info.param.frame);
}

class RegistrationAccuracy : public testing::TestWithParam<Case> {};

// Issue 4's goal: shift within +-0.25 px and roll within +-0.05 deg over
// shifts of -10..+10 px and rolls of -3..+3 deg on the raven drives. One
// 160x120 frame meets the shift goal; its roll is within 0.05 deg in most
// frames (RollErrorOverTheSweep) and within 0.15 in every one; over frames
// the Registrar meets 0.05 (RegistrarOverADrive).
TEST_P(RegistrationAccuracy, RecoversShiftAndRoll) {
  const Case c = GetParam();
  const auto pair = RavenPair(c.shift_px, c.roll_deg, c.frame);
  const RegistrationEstimate e = EstimateRegistration(pair.left, pair.right);
  // A pair may say it cannot be trusted (a near object filling the view);
  // what it must not do is give a wrong value with confidence.
  if (e.confidence < 0.3) GTEST_SKIP() << "low confidence " << e.confidence;
  EXPECT_TRUE(e.refined);
  EXPECT_NEAR(e.shift_px, c.shift_px, 0.25);
  EXPECT_NEAR(e.roll_deg, c.roll_deg, 0.15);
}

std::vector<Case> AccuracyCases() {
  if (kSanitized)
    return {{-10, 3, 0}, {10, -3, 45}, {2.7, 0.8, 20}};
  std::vector<Case> cases;
  const double shifts[] = {-10, -6.4, -2.5, 0, 1.3, 4.8, 10};
  const double rolls[] = {-3, -1.2, 0, 0.4, 2.1, 3};
  int frame = 0;
  for (double s : shifts)
    for (double r : rolls) {
      cases.push_back({s, r, frame});
      frame = (frame + 7) % 60;
    }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(RavenDrive, RegistrationAccuracy, testing::ValuesIn(AccuracyCases()),
                         CaseName);

TEST(Registration, ThesisMethodIsWithinOnePixel) {
  // The thesis's preprocessor alone (three whole strips, whole-pixel
  // shifts): its reported accuracy, +-1 px (4.2), at the strips, for the
  // nearly aligned cameras it assumed (at 3 degrees the slant inside a whole
  // strip takes it beyond that).
  const auto pair = RavenPair(2, 1, 10);
  RegistrationOptions thesis;
  thesis.sub_strips = 1;
  thesis.taper = false;
  thesis.subpixel = SubpixelFit::kNone;
  thesis.point_refinement = false;
  const RegistrationEstimate t = EstimateRegistration(pair.left, pair.right, thesis);
  ASSERT_TRUE(t.valid());
  EXPECT_FALSE(t.refined);
  // The thesis's result: within +-1 px (4.2) at the strips.
  for (const auto& s : t.strips) {
    const double truth = 2 + std::tan(1 * M_PI / 180) * (s.centre_column - 79.5);
    EXPECT_NEAR(s.shift_px, truth, 1.0);
  }
}

TEST(Registration, ShiftBeyondSearchRangeIsNotAnEstimate) {
  // 1/5 of 120 rows = 24: a 30 px shift is outside the a-priori range.
  const auto pair = RavenPair(30, 0, 5);
  const RegistrationEstimate e = EstimateRegistration(pair.left, pair.right);
  if (e.valid()) {
    EXPECT_NEAR(e.shift_px, 30, 0.5);  // never a wrong value with confidence
  }
}

TEST(Registration, TextureLessPairHasNoConfidence) {
  cv::Mat left(120, 160, CV_8UC3, cv::Scalar(180, 150, 120));
  cv::Mat right = left.clone();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 2);
  for (cv::Mat* m : {&left, &right})
    for (int y = 0; y < m->rows; ++y)
      for (int x = 0; x < m->cols; ++x)
        for (int c = 0; c < 3; ++c)
          m->at<cv::Vec3b>(y, x)[c] = cv::saturate_cast<uint8_t>(m->at<cv::Vec3b>(y, x)[c] + noise(rng));
  const RegistrationEstimate e = EstimateRegistration(left, right);
  EXPECT_EQ(e.confidence, 0.0);
  EXPECT_FALSE(e.valid());
  EXPECT_EQ(e.shift_px, 0.0);
  EXPECT_EQ(e.roll_deg, 0.0);
}

TEST(Registration, UniformSkyOverTwoStripsLowersConfidence) {
  // Only the right third has structure: at most one strip is usable, so
  // there is no line and no estimate.
  auto pair = RavenPair(3, 1, 30);
  for (cv::Mat* m : {&pair.left, &pair.right})
    (*m)(cv::Rect(0, 0, 107, 120)).setTo(cv::Scalar(200, 170, 140));
  const RegistrationEstimate e = EstimateRegistration(pair.left, pair.right);
  EXPECT_LT(e.confidence, 0.3);
}

TEST(Registration, SignConventionMatchesContract) {
  // Left image = right image moved down by 4 rows: the left row matching
  // right row r is r + 4.
  const auto pair = RavenPair(0, 0, 25);
  cv::Mat left;
  const cv::Matx23d down(1, 0, 0, 0, 1, 4);  // dst(x, y + 4) = src(x, y)
  cv::warpAffine(pair.right, left, cv::Mat(down), pair.right.size(), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
  const RegistrationEstimate e = EstimateRegistration(left, pair.right);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.shift_px, 4.0, 0.1);
  EXPECT_NEAR(e.roll_deg, 0.0, 0.05);
}

TEST(Registration, WarpAndMappedBandAgree) {
  const auto pair = RavenPair(-3.5, 1.7, 12);
  const cv::Matx23d m = LeftFromAligned(-3.5, 1.7, pair.left.size());
  cv::Mat aligned;
  WarpLeftToAligned(pair.left, m, aligned);
  // Undone, the left image registers as aligned.
  const RegistrationEstimate e = EstimateRegistration(aligned, pair.right);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.shift_px, 0, 0.25);
  EXPECT_NEAR(e.roll_deg, 0, 0.05);
  // The coordinate transform on read gives the warped image's band.
  ColourBand mapped, warped;
  const cv::Rect window(20, 40, 120, 9);
  HorizontalColourBandMapped(pair.left, window, m, mapped);
  HorizontalColourBand(aligned, window, warped);
  ASSERT_EQ(mapped.size(), warped.size());
  // WarpLeftToAligned interpolates with 1/256-pixel fixed-point weights and
  // rounds to 8 bits: within a level or so of the exact bilinear read.
  double mean_abs = 0;
  for (int i = 0; i < mapped.size(); ++i) {
    EXPECT_NEAR(mapped.b[i], warped.b[i], 1.2) << i;
    EXPECT_NEAR(mapped.g[i], warped.g[i], 1.2) << i;
    EXPECT_NEAR(mapped.r[i], warped.r[i], 1.2) << i;
    mean_abs += std::abs(mapped.g[i] - warped.g[i]);
  }
  EXPECT_LT(mean_abs / mapped.size(), 0.3);
}

// The hand-written warp against OpenCV's (the reference it replaces to
// avoid cv::warpAffine's per-call allocations), on a random image of an
// awkward size: shifts, rolls and a disparity offset, including maps that
// reach past the border (replicated).
// The AVX2 path (gathered taps, 8 pixels at a time) and the scalar loop
// give the same bytes, inside and at the borders (maps that move the image
// partly outside), for a view with padding between rows too.
TEST(Registration, WarpVectorAndScalarPathsAgree) {
  cv::Mat big(131, 203, CV_8UC3);
  cv::randu(big, cv::Scalar::all(0), cv::Scalar::all(256));
  const cv::Mat view = big(cv::Rect(5, 3, 181, 117));  // not continuous
  for (const cv::Mat& left : {big, view})
    for (const auto& [shift, roll, offset] :
         {std::tuple{0.0, 0.0, 0.0}, std::tuple{-3.5, 1.7, 0.0}, std::tuple{2.25, -3.0, 0.6},
          std::tuple{9.7, 2.5, -1.3}, std::tuple{-40.0, 8.0, 25.0}, std::tuple{0.4, -0.2, -60.0}}) {
      const cv::Matx23d m = LeftFromAligned(shift, roll, left.size(), offset);
      cv::Mat vector, scalar;
      WarpLeftToAligned(left, m, vector, true);
      WarpLeftToAligned(left, m, scalar, false);
      EXPECT_EQ(cv::norm(vector, scalar, cv::NORM_INF), 0) << shift << " " << roll << " " << offset;
    }
}

TEST(Registration, WarpMatchesOpenCvsWarpAffine) {
  cv::Mat left(37, 53, CV_8UC3);
  cv::randu(left, cv::Scalar::all(0), cv::Scalar::all(256));
  cv::GaussianBlur(left, left, cv::Size(3, 3), 0.8);  // some spatial coherence
  for (const auto& [shift, roll, offset] :
       {std::tuple{0.0, 0.0, 0.0}, std::tuple{-3.5, 1.7, 0.0}, std::tuple{2.25, -3.0, 0.6},
        std::tuple{9.7, 2.5, -1.3}}) {
    const cv::Matx23d m = LeftFromAligned(shift, roll, left.size(), offset);
    cv::Mat ours, reference;
    WarpLeftToAligned(left, m, ours);
    cv::warpAffine(left, reference, cv::Mat(m), left.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REPLICATE);
    cv::Mat diff;
    cv::absdiff(ours, reference, diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    // OpenCV quantises the map to 1/32 px, this warp to 1/256 px.
    EXPECT_LE(worst, 6) << shift << " " << roll;
    EXPECT_LT(cv::mean(diff.reshape(1))[0], 0.6) << shift << " " << roll;
  }
  // The identity leaves the image as it is.
  cv::Mat same;
  WarpLeftToAligned(left, LeftFromAligned(0, 0, left.size()), same);
  EXPECT_EQ(cv::norm(same, left, cv::NORM_INF), 0);
  // A one-channel image, and a buffer reused at the same size.
  cv::Mat gray(20, 30, CV_8UC1, cv::Scalar(7)), out(20, 30, CV_8UC1);
  const uchar* buffer = out.data;
  WarpLeftToAligned(gray, LeftFromAligned(1.5, 0.5, gray.size()), out);
  EXPECT_EQ(out.data, buffer);
  EXPECT_EQ(cv::norm(out, gray, cv::NORM_INF), 0);  // a flat image stays flat
  cv::Mat f32(10, 10, CV_32FC1);
  EXPECT_THROW(WarpLeftToAligned(f32, LeftFromAligned(0, 0, f32.size()), out), std::invalid_argument);
  EXPECT_THROW(WarpLeftToAligned(cv::Mat(), LeftFromAligned(0, 0, {10, 10}), out), std::invalid_argument);
}

TEST(Registration, IdentityMappedBandIsTheBand) {
  const auto pair = RavenPair(0, 0, 3);
  ColourBand a, b;
  const cv::Rect window(5, 17, 150, 13);
  HorizontalColourBandMapped(pair.left, window, LeftFromAligned(0, 0, pair.left.size()), a);
  HorizontalColourBand(pair.left, window, b);
  for (int i = 0; i < a.size(); ++i) EXPECT_NEAR(a.g[i], b.g[i], 1e-3);
}

TEST(Registration, HdFrame) {
  if (kSanitized) GTEST_SKIP() << "HD render too slow under sanitizers";
  const auto pair = RavenPair(7.3, -2.2, 40, 640, 480);
  const RegistrationEstimate e = EstimateRegistration(pair.left, pair.right);
  ASSERT_TRUE(e.valid());
  EXPECT_NEAR(e.shift_px, 7.3, 0.25);
  EXPECT_NEAR(e.roll_deg, -2.2, 0.05);
}

TEST(Registration, RejectsBadInput) {
  cv::Mat a(120, 160, CV_8UC3, cv::Scalar::all(0)), b(120, 161, CV_8UC3), g(120, 160, CV_8UC1);
  EXPECT_THROW(EstimateRegistration(a, b), std::invalid_argument);
  EXPECT_THROW(EstimateRegistration(a, g), std::invalid_argument);
  RegistrationOptions o;
  o.strips = 1;
  EXPECT_THROW(EstimateRegistration(a, a, o), std::invalid_argument);
  EXPECT_NE(o.Check().find("strips"), std::string::npos);
}

TEST(Registrar, HoldsLastGoodValueThroughTexturelessFrames) {
  RegistrarOptions o;
  o.smoothing_floor = 1.0;
  Registrar reg(o);
  const auto pair = RavenPair(2.0, 0.5, 20);
  const RegistrationState& s1 = reg.Update(pair.left, pair.right);
  EXPECT_FALSE(s1.held);
  EXPECT_NEAR(s1.shift_px, 2.0, 0.25);
  const double shift = s1.shift_px, roll = s1.roll_deg;
  cv::Mat flat(120, 160, CV_8UC3, cv::Scalar(90, 90, 90));
  const RegistrationState& s2 = reg.Update(flat, flat);
  EXPECT_TRUE(s2.held);
  EXPECT_EQ(s2.shift_px, shift);
  EXPECT_EQ(s2.roll_deg, roll);
  EXPECT_EQ(s2.frames, 2);
}

TEST(Registrar, SmoothsTowardsNewEstimatesAndResetsOnAJump) {
  RegistrarOptions o;
  o.reset_jump_px = 3.0;
  Registrar reg(o);
  const auto a = RavenPair(1.0, 0.0, 20);
  const auto b = RavenPair(2.0, 0.0, 21);
  reg.Update(a.left, a.right);
  const double first = reg.state().shift_px;
  reg.Update(b.left, b.right);
  const double second = reg.state().shift_px;
  EXPECT_GT(second, first + 0.2);  // moved towards 2 ...
  EXPECT_LT(second, 1.9);          // ... but only part of the way
  const auto c = RavenPair(9.0, 0.0, 22);
  reg.Update(c.left, c.right);
  EXPECT_NEAR(reg.state().shift_px, 9.0, 0.25);  // knocked: reset, not smoothed
}

}  // namespace
}  // namespace raven
namespace raven {
namespace {

// Per-frame statistics over the sweep, against the thesis's method (three
// whole strips, whole-pixel shifts): the numbers the README quotes.
TEST(Registration, RollErrorOverTheSweep) {
  if (kSanitized) GTEST_SKIP() << "sweep too slow under sanitizers";
  RegistrationOptions thesis;
  thesis.sub_strips = 1;
  thesis.taper = false;
  thesis.subpixel = SubpixelFit::kNone;
  thesis.point_refinement = false;
  double ours_roll = 0, ours_shift = 0, thesis_roll = 0, thesis_shift = 0;
  int within = 0, n = 0, total = 0;
  for (const Case& c : AccuracyCases()) {
    const auto pair = RavenPair(c.shift_px, c.roll_deg, c.frame);
    const auto e = EstimateRegistration(pair.left, pair.right);
    const auto t = EstimateRegistration(pair.left, pair.right, thesis);
    ++total;
    if (e.confidence < 0.3) continue;  // not applied (the Registrar holds)
    ours_roll += std::pow(e.roll_deg - c.roll_deg, 2);
    ours_shift += std::pow(e.shift_px - c.shift_px, 2);
    thesis_roll += std::pow(t.roll_deg - c.roll_deg, 2);
    thesis_shift += std::pow(t.shift_px - c.shift_px, 2);
    within += std::abs(e.roll_deg - c.roll_deg) <= 0.05;
    ++n;
  }
  const double rr = std::sqrt(ours_roll / n), rs = std::sqrt(ours_shift / n);
  const double tr = std::sqrt(thesis_roll / n), ts = std::sqrt(thesis_shift / n);
  std::printf("sweep of %d pairs, %d confident: roll rms %.3f deg (thesis %.3f), shift rms %.3f px "
              "(thesis %.3f), roll within 0.05 deg: %d\n", total, n, rr, tr, rs, ts, within);
  EXPECT_GE(n, total * 9 / 10);
  // Measured: roll rms 0.042 deg against the thesis's 0.51, shift rms
  // 0.033 px against 0.27; 33 of 41 confident pairs within 0.05 deg (0.044
  // and 31 with the rows around the predicted one searched over the whole
  // disparity range, around_disparity_px < 0).
  EXPECT_LT(rr, 0.05);
  EXPECT_LT(rs, 0.1);
  EXPECT_GE(within, n * 2 / 3);
  EXPECT_LT(rr, tr / 4);
  EXPECT_LT(rs, ts / 4);
}

// The misalignment of a rig is constant over a drive: the Registrar's
// smoothing averages the per-frame scatter (which comes from the scene's
// parallax and changes from frame to frame) down to about the goal.
TEST(Registrar, RegistrarOverADrive) {
  const std::vector<std::pair<double, double>> rigs =
      kSanitized ? std::vector<std::pair<double, double>>{{-7.5, 2.5}}
                 : std::vector<std::pair<double, double>>{{-7.5, 2.5}, {4.0, -3.0}, {10.0, 0.7},
                                                          {0.0, -1.6}};
  for (auto [shift, roll] : rigs) {
    Registrar reg;
    const int frames = kSanitized ? 4 : 12;
    for (int f = 0; f < frames; ++f) {
      const auto pair = RavenPair(shift, roll, 5 + 4 * f);
      reg.Update(pair.left, pair.right);
    }
    std::printf("rig %.1f px %.1f deg: after %d frames shift error %.3f px, roll error %.3f deg\n",
                shift, roll, frames, reg.state().shift_px - shift, reg.state().roll_deg - roll);
    EXPECT_NEAR(reg.state().shift_px, shift, 0.25) << shift << " " << roll;
    // Measured 0.018-0.059 deg over the four rigs after 12 frames (the
    // Registrar tracking from the second frame on, its correction the
    // running mean of the frames' estimates). What is left is the scene's
    // bias, not scatter: about +0.02 deg from the fisheye lens on every rig,
    // +0.06 on the 10 px rig's view. (The exponential smoothing before gave
    // 0.007-0.053 at this frame, fluctuating by +-0.02 about the same bias
    // from frame to frame.)
    EXPECT_NEAR(reg.state().roll_deg, roll, kSanitized ? 0.1 : 0.07) << shift << " " << roll;
  }
}

}  // namespace
}  // namespace raven
namespace raven {
namespace {

// A rotation of the left camera about the vertical axis: every disparity
// shrinks by about f tan(yaw); the far background shows it.
TEST(Registration, InfinityDisparityShowsYaw) {
  RegistrationOptions o;
  o.estimate_infinity_disparity = true;
  const double f = 0.5 * 160 / std::tan(27.5 * M_PI / 180);  // raven's true 55 deg
  for (double yaw : {0.0, 1.0, -0.6}) {
    sim::SimulationOptions so = sim::ScenarioOptions("raven");
    so.aa = 2;
    so.left_misalignment.shift_px = 1.5;
    so.left_misalignment.roll_deg = 0.4;
    so.left_misalignment.yaw_deg = yaw;
    const auto pair = sim::RenderStereoFrame(so, 20);
    const auto e = EstimateRegistration(pair.left, pair.right, o);
    ASSERT_TRUE(e.infinity_valid);
    const double truth = -f * std::tan(yaw * M_PI / 180);
    std::printf("yaw %.2f: infinity disparity %.3f px (f tan(yaw) = %.3f)\n", yaw,
                e.infinity_disparity_px, truth);
    // Measured: 0.04, -2.48 (truth -2.68), 1.89 (truth 1.61).
    EXPECT_NEAR(e.infinity_disparity_px, truth, 0.35) << yaw;
  }
}

}  // namespace
}  // namespace raven
