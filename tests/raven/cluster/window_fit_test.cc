// Colour window fitting (window_fit.h) on images with known answers: a
// sign-coloured disc or square on textured clutter, from windows that hold a
// piece of it or the target and its surroundings.
#include "raven/cluster/window_fit.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "raven/cluster/feature_integral.h"

namespace raven {
namespace {

// Green-brown clutter (a tree crown): per-pixel noise of +-12 levels about
// a dark green, with a few darker blotches.
cv::Mat Clutter(cv::Size size, uint32_t seed) {
  cv::Mat img(size, CV_8UC3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> noise(-12, 12);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      img.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uint8_t>(40 + noise(rng)),
                                          cv::saturate_cast<uint8_t>(90 + noise(rng)),
                                          cv::saturate_cast<uint8_t>(50 + noise(rng)));
  return img;
}

// Features on the outline of `box` (what the contrast classifier gives a
// sharp-edged target): every pixel of its one-pixel border.
std::vector<cv::Point> Outline(const cv::Rect& box) {
  std::vector<cv::Point> points;
  for (int x = box.x; x < box.x + box.width; ++x) {
    points.emplace_back(x, box.y);
    points.emplace_back(x, box.y + box.height - 1);
  }
  for (int y = box.y + 1; y < box.y + box.height - 1; ++y) {
    points.emplace_back(box.x, y);
    points.emplace_back(box.x + box.width - 1, y);
  }
  return points;
}

const cv::Scalar kSignRed(40, 40, 200);

TEST(WindowFit, APieceOfASquareSignGrowsToTheWholeSign) {
  cv::Mat img = Clutter({80, 60}, 1);
  const cv::Rect sign(30, 20, 12, 12);
  cv::rectangle(img, sign, kSignRed, cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  o.grow_on_low_contrast = true;  // the first ring lies half on the sign
  // A bin-sized window on the sign's top-left corner, half on the clutter.
  const WindowFit f = FitWindowToColourRegion(img, cv::Rect(27, 17, 6, 6), o, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, sign);
  EXPECT_EQ(f.region_px, sign.area());
  EXPECT_GT(f.seed_contrast, o.min_seed_contrast);
}

TEST(WindowFit, AWindowLargerThanAFarSignShrinksToIt) {
  cv::Mat img = Clutter({80, 60}, 2);
  const cv::Point centre(40, 30);
  cv::circle(img, centre, 2, kSignRed, cv::FILLED);  // a 5x5 disc
  WindowFitWorkspace ws;
  const WindowFit f = FitWindowToColourRegion(img, cv::Rect(37, 26, 6, 6), {}, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, cv::Rect(38, 28, 5, 5));
}

TEST(WindowFit, ATargetLargerThanTheSearchRegionGrowsIt) {
  cv::Mat img = Clutter({160, 120}, 3);
  const cv::Rect sign(40, 30, 40, 30);
  cv::rectangle(img, sign, kSignRed, cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  // 4x4 window: S reaches 6 px beyond it, then 12 after one growth - all
  // on the sign, whose colour is then the "background": not enough for a
  // 40x30 sign from its middle.
  const cv::Rect window(58, 43, 4, 4);
  WindowFit f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kLowContrast);  // by default, no growth for that
  EXPECT_EQ(f.rect, window);
  o.grow_on_low_contrast = true;
  o.max_growths = 1;
  f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kLowContrast);
  EXPECT_EQ(f.rect, window);  // left as the zoom made it
  o.max_growths = 3;          // 6 -> 12 -> 24 px: beyond the whole sign
  f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, sign);
}

TEST(WindowFit, ARegionThatOutgrowsTheLargestSearchRegionIsUnbounded) {
  // A red band across the image behind a small window: the ring's top and
  // bottom are clutter (the seed stands out), its sides red (the fill runs
  // out of S).
  cv::Mat img = Clutter({160, 60}, 11);
  cv::rectangle(img, cv::Rect(0, 26, 160, 8), kSignRed, cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  o.max_growths = 1;
  const cv::Rect window(70, 27, 6, 6);
  const WindowFit f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kUnbounded) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, window);
}

TEST(WindowFit, AnObjectCutByTheImageBorderIsBoundedByIt) {
  cv::Mat img = Clutter({80, 60}, 4);
  const cv::Rect sign(0, 10, 8, 10);  // cut by the left border
  cv::rectangle(img, sign, kSignRed, cv::FILLED);
  WindowFitWorkspace ws;
  const WindowFit f = FitWindowToColourRegion(img, cv::Rect(0, 12, 6, 6), {}, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, sign);
}

TEST(WindowFit, NothingConspicuousLeavesTheWindowAlone) {
  const cv::Mat img = Clutter({80, 60}, 5);
  WindowFitWorkspace ws;
  const cv::Rect window(30, 20, 6, 6);
  const WindowFit f = FitWindowToColourRegion(img, window, {}, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kLowContrast);
  EXPECT_EQ(f.rect, window);
  EXPECT_LT(f.seed_contrast, WindowFitOptions{}.min_seed_contrast);
}

TEST(WindowFit, ARegionOfThreePixelsIsTooSmall) {
  // A three-pixel white line (a hot spot): fewer than min_region_px = 4.
  cv::Mat img = Clutter({80, 60}, 6);
  for (int y = 29; y <= 31; ++y) img.at<cv::Vec3b>(y, 40) = cv::Vec3b(255, 255, 255);
  WindowFitWorkspace ws;
  const cv::Rect window(38, 28, 6, 6);
  const WindowFit f = FitWindowToColourRegion(img, window, {}, ws);
  EXPECT_EQ(f.status, WindowFitStatus::kTooSmall);
  EXPECT_EQ(f.rect, window);
  EXPECT_EQ(f.region_px, 3);
}

TEST(WindowFit, TheZoomsEdgeTestRejectsARegionWithoutContrastAlongItsEdges) {
  cv::Mat img = Clutter({80, 60}, 7);
  const cv::Rect sign(30, 20, 12, 12);
  cv::rectangle(img, sign, kSignRed, cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  o.grow_on_low_contrast = true;
  const cv::Rect window(27, 17, 6, 6);
  // Features along the sign's outline: the fit stands.
  FeatureIntegral outline;
  outline.Build(Outline(sign), img.size());
  WindowFit f = FitWindowToColourRegion(img, window, o, ws, &outline);
  EXPECT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, sign);
  // Features only on its left edge (a region that spilled over lawn, say):
  // the window stays as the zoom made it.
  std::vector<cv::Point> left_only;
  for (int y = sign.y; y < sign.y + sign.height; ++y) left_only.emplace_back(sign.x, y);
  FeatureIntegral partial;
  partial.Build(left_only, img.size());
  f = FitWindowToColourRegion(img, window, o, ws, &partial);
  EXPECT_EQ(f.status, WindowFitStatus::kNoEdgeSupport);
  EXPECT_EQ(f.rect, window);
}

TEST(WindowFit, ATightToleranceStopsAtTheSignsRim) {
  // A red face with a darker rim two levels of 25 apart per channel: the
  // default tolerance takes both, a tight one the face alone.
  cv::Mat img = Clutter({80, 60}, 8);
  cv::rectangle(img, cv::Rect(28, 18, 16, 16), cv::Scalar(40, 40, 160), cv::FILLED);
  cv::rectangle(img, cv::Rect(30, 20, 12, 12), cv::Scalar(40, 40, 200), cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  o.join_foreground = false;  // the plain fill: colour likeness alone
  o.tolerance = 45;
  WindowFit f = FitWindowToColourRegion(img, cv::Rect(33, 23, 6, 6), o, ws);
  EXPECT_EQ(f.rect, cv::Rect(28, 18, 16, 16));
  o.tolerance = 20;
  f = FitWindowToColourRegion(img, cv::Rect(33, 23, 6, 6), o, ws);
  EXPECT_EQ(f.rect, cv::Rect(30, 20, 12, 12));
}

TEST(WindowFit, TheHybridFillKeepsASignFaceCutByItsFigure) {
  // A yellow face cut in two by a dark vertical bar (a walker, an arrow),
  // on clutter: the plain fill stops at the bar, the hybrid one takes the
  // bar too (unlike every ring colour) and so the whole face.
  cv::Mat img = Clutter({80, 60}, 12);
  const cv::Rect face(30, 20, 13, 12);
  cv::rectangle(img, face, cv::Scalar(0, 210, 230), cv::FILLED);
  cv::rectangle(img, cv::Rect(36, 20, 2, 12), cv::Scalar(20, 20, 20), cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  const cv::Rect window(29, 22, 6, 6);  // on the left half
  o.join_foreground = false;
  WindowFit f = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, cv::Rect(30, 20, 6, 12));
  o.join_foreground = true;
  f = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, face);
  EXPECT_EQ(f.region_px, face.area());
}

TEST(WindowFit, TheHybridRegionReachesEveryPieceOfAFaceThroughItsFigure) {
  // A yellow face cut into four by a dark cross: the plain fill holds one
  // quarter; the hybrid region grows from the quarter's rejected rim over
  // the cross (unlike every ring colour) into the three other quarters,
  // which join by the plain test: the whole face, every pixel once.
  cv::Mat img = Clutter({90, 70}, 21);
  const cv::Rect face(30, 20, 17, 15);
  cv::rectangle(img, face, cv::Scalar(0, 210, 230), cv::FILLED);
  cv::rectangle(img, cv::Rect(37, 20, 2, 15), cv::Scalar(20, 20, 20), cv::FILLED);
  cv::rectangle(img, cv::Rect(30, 26, 17, 2), cv::Scalar(20, 20, 20), cv::FILLED);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  const cv::Rect window(39, 28, 8, 7);  // the lower right quarter (S holds the face)
  o.join_foreground = false;
  WindowFit f = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, cv::Rect(39, 28, 8, 7));
  EXPECT_EQ(f.region_px, 8 * 7);
  o.join_foreground = true;
  f = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, face);
  EXPECT_EQ(f.region_px, face.area());
  // The same fit again in the same workspace (stamps of earlier fits left
  // in it) gives the same answer.
  const WindowFit again = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_EQ(again.rect, f.rect);
  EXPECT_EQ(again.region_px, f.region_px);
}

// A red face on clutter with a second patch of another colour (touching it,
// or inside it).
cv::Mat FaceWithPatch(uint32_t seed, const cv::Rect& face, const cv::Rect& patch, const cv::Scalar& colour) {
  cv::Mat img = Clutter({80, 70}, seed);
  cv::rectangle(img, face, kSignRed, cv::FILLED);
  cv::rectangle(img, patch, colour, cv::FILLED);
  return img;
}

const cv::Scalar kDarkBlue(100, 30, 20);

TEST(WindowFit, AHybridRegionLeakingOutOfTheFaceKeepsTheFacesBoxBeside) {
  // A red face on clutter, and above it, touching its top edge, a dark blue
  // patch (a facade window behind a sign) that S's border misses: unlike
  // every ring colour, it joins the hybrid region, whose box then reaches
  // 12 px past the face's 12 px (more than a quarter): the face's own box is
  // kept beside it.
  const cv::Rect face(30, 20, 12, 12);
  const cv::Mat img = FaceWithPatch(31, face, cv::Rect(36, 8, 14, 12), kDarkBlue);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  WindowFit f = FitWindowToColourRegion(img, face, o, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, cv::Rect(30, 8, 20, 24));
  EXPECT_TRUE(f.face_alternative);
  EXPECT_EQ(f.face_rect, face);
  // Off: the hybrid box alone, as before.
  o.max_hybrid_extension = -1;
  f = FitWindowToColourRegion(img, face, o, ws);
  EXPECT_EQ(f.rect, cv::Rect(30, 8, 20, 24));
  EXPECT_FALSE(f.face_alternative);
  // A reach within the bound: a patch 3 px tall (a quarter of the face).
  o = {};
  const cv::Mat low = FaceWithPatch(31, face, cv::Rect(36, 17, 14, 3), kDarkBlue);
  f = FitWindowToColourRegion(low, face, o, ws);
  EXPECT_EQ(f.rect, cv::Rect(30, 17, 20, 15));
  EXPECT_TRUE(f.face_alternative) << "8 px to the right is past 3";
  o.max_hybrid_extension = 0.7;  // 8 px allowed: within
  f = FitWindowToColourRegion(low, face, o, ws);
  EXPECT_EQ(f.rect, cv::Rect(30, 17, 20, 15));
  EXPECT_FALSE(f.face_alternative);
}

TEST(WindowFit, AFigureInsideItsFaceAddsNoFaceBox) {
  // A red face with an ochre figure inside it (not cutting it; less
  // conspicuous than the red, so the seed is on the face): the plain region
  // is the face's red ring, whose box is the face's; the hybrid one adds the
  // figure, inside that box: nothing reaches past it. (Had the figure won
  // the seed, its box would be the plain one and kept beside the face's.)
  const cv::Rect face(30, 20, 14, 12);
  const cv::Mat img = FaceWithPatch(32, face, cv::Rect(34, 24, 6, 4), cv::Scalar(0, 160, 160));
  WindowFitWorkspace ws;
  const WindowFit f = FitWindowToColourRegion(img, face, {}, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, face);
  EXPECT_EQ(f.region_px, face.area());
  EXPECT_FALSE(f.face_alternative);
}

// A beige facade with sensor noise of +-6 levels per channel, and on it a
// faint pink patch (38 units from the facade's colour, eq. 3-1): within the
// default tolerance (34) of many noisy facade pixels.
const cv::Scalar kFacade(110, 125, 140), kFaintPink(110, 115, 177);
cv::Mat FacadeWithPatches(uint32_t seed, const std::vector<std::pair<cv::Rect, cv::Scalar>>& patches) {
  cv::Mat img(70, 90, CV_8UC3, kFacade);
  for (const auto& [rect, colour] : patches) cv::rectangle(img, rect, colour, cv::FILLED);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> noise(-6, 6);
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      cv::Vec3b& p = img.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uint8_t>(p[c] + noise(rng));
    }
  return img;
}

TEST(WindowFit, AFaintSignLeakingIntoItsBackgroundGetsAFaintBoxBeside) {
  const cv::Rect sign(40, 30, 4, 4);
  const cv::Mat img = FacadeWithPatches(41, {{sign, kFaintPink}});
  const cv::Rect window(39, 29, 6, 6);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  o.faint_tolerance_ratio = 0;  // off: the fill at 34 runs into the facade
  WindowFit f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_GE(f.seed_contrast, 30.0);
  EXPECT_LT(f.seed_contrast, 34.0 / 0.6);
  EXPECT_NE(f.rect, sign) << WindowFitStatusName(f.status);
  EXPECT_FALSE(f.faint_alternative);
  // On (0.6): filled again at 0.6 x the seed's contrast (about 23), the
  // region is the sign, corresponded beside whatever the first fill gave.
  o = {};
  f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_NE(f.rect, sign);
  ASSERT_TRUE(f.faint_alternative);
  EXPECT_EQ(f.faint_rect, sign);
  EXPECT_FALSE(f.faint_face_alternative);
  std::vector<cv::Rect> rects;
  std::vector<int> of;
  AppendAlternativeBoxes(f, 7, rects, of);
  EXPECT_EQ(rects, std::vector<cv::Rect>{sign});
  EXPECT_EQ(of, std::vector<int>{7});
  // A conspicuous sign (its contrast past 34 / 0.6) is fitted once.
  const cv::Mat strong = FacadeWithPatches(41, {{sign, kSignRed}});
  f = FitWindowToColourRegion(strong, window, o, ws);
  ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
  EXPECT_EQ(f.rect, sign);
  EXPECT_FALSE(f.faint_alternative);
}

TEST(WindowFit, AFaintRegionReachingFarPastItsWindowIsNotKept) {
  // A faint stripe 14 px long under a bin-sized window, reaching 6 px past
  // it on the left: a slice of a gradient, not a faint object under the
  // window (faint_reach_px).
  const cv::Rect stripe(34, 30, 14, 4);
  const cv::Mat img = FacadeWithPatches(42, {{stripe, kFaintPink}});
  const cv::Rect window(40, 29, 6, 6);
  WindowFitWorkspace ws;
  WindowFitOptions o;
  WindowFit f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_FALSE(f.faint_alternative);
  o.faint_reach_px = 6;
  f = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_TRUE(f.faint_alternative);
  EXPECT_EQ(f.faint_rect, stripe);
  // Nor is one thinner than faint_min_side_px.
  o.faint_min_side_px = 5;
  f = FitWindowToColourRegion(img, window, o, ws);
  EXPECT_FALSE(f.faint_alternative);
}

TEST(WindowFit, AFaintSignBesideAConspicuousShadowGetsItsFaintSecondBox) {
  // The yield sign's case on the `raven` drive: a dark trunk wins the
  // window's seed (the first fit), the faint sign beside it is the second
  // fit's seed, and the second fill at 34 runs into the facade (its plain
  // region takes a rim of facade pixels, its hybrid one the trunk too): the
  // faint box is the sign's.
  const cv::Rect trunk(36, 28, 3, 12), sign(40, 30, 4, 4);
  const cv::Mat img = FacadeWithPatches(41, {{trunk, cv::Scalar(20, 40, 30)}, {sign, kFaintPink}});
  const std::vector<cv::Rect> zoom = {cv::Rect(35, 28, 10, 10)};
  std::vector<cv::Rect> fitted = zoom;
  std::vector<WindowFit> fits;
  WindowFitWorkspace ws;
  WindowFitOptions o;
  FitWindowsToColourRegions(img, fitted, o, fits, ws);
  ASSERT_EQ(fits[0].status, WindowFitStatus::kFitted) << WindowFitStatusName(fits[0].status);
  EXPECT_EQ(fits[0].rect, trunk);
  EXPECT_FALSE(fits[0].faint_alternative);
  std::vector<cv::Rect> seconds;
  std::vector<int> second_of;
  FitSecondColourRegions(img, zoom, fits, o, seconds, second_of, ws);
  EXPECT_EQ(seconds, (std::vector<cv::Rect>{cv::Rect(36, 28, 9, 12), cv::Rect(39, 30, 6, 4), sign}));
  EXPECT_EQ(second_of, (std::vector<int>{0, 0, 0}));
  o.faint_tolerance_ratio = 0;
  FitSecondColourRegions(img, zoom, fits, o, seconds, second_of, ws);
  EXPECT_EQ(seconds, (std::vector<cv::Rect>{cv::Rect(36, 28, 9, 12), cv::Rect(39, 30, 6, 4)}));
}

TEST(WindowFit, AlternativeBoxesAreAppendedOnceEach) {
  WindowFit f;
  f.status = WindowFitStatus::kFitted;
  f.rect = cv::Rect(10, 10, 8, 8);
  f.face_alternative = true;
  f.face_rect = cv::Rect(10, 12, 8, 6);
  f.faint_alternative = true;
  f.faint_rect = f.rect;  // repeats the fit: not again
  f.faint_face_alternative = true;
  f.faint_face_rect = f.face_rect;  // repeats the face box: not again
  std::vector<cv::Rect> rects = {cv::Rect(0, 0, 1, 1)};
  std::vector<int> of = {0};
  AppendAlternativeBoxes(f, 3, rects, of);
  EXPECT_EQ(rects, (std::vector<cv::Rect>{cv::Rect(0, 0, 1, 1), cv::Rect(10, 12, 8, 6)}));
  EXPECT_EQ(of, (std::vector<int>{0, 3}));
  // An unfitted window's faint box is all it has; its rect (the zoom's) is
  // not an alternative of itself, but a faint box equal to it is one.
  WindowFit u;
  u.status = WindowFitStatus::kUnbounded;
  u.rect = cv::Rect(4, 4, 6, 6);
  u.face_alternative = true;  // meaningless unless fitted: ignored
  u.face_rect = cv::Rect(5, 5, 2, 2);
  u.faint_alternative = true;
  u.faint_rect = u.rect;
  rects.clear();
  of.clear();
  AppendAlternativeBoxes(u, 1, rects, of);
  EXPECT_EQ(rects, std::vector<cv::Rect>{u.rect});
  EXPECT_EQ(of, std::vector<int>{1});
}

TEST(WindowFit, AllWindowsAreFittedInPlace) {
  cv::Mat img = Clutter({80, 60}, 9);
  const cv::Rect a(10, 10, 8, 8), b(50, 30, 10, 6);
  cv::rectangle(img, a, kSignRed, cv::FILLED);
  cv::rectangle(img, b, cv::Scalar(0, 220, 240), cv::FILLED);  // yellow
  std::vector<cv::Rect> windows = {cv::Rect(8, 8, 6, 6), cv::Rect(30, 40, 6, 6),
                                   cv::Rect(52, 31, 6, 4)};
  std::vector<WindowFit> fits;
  WindowFitWorkspace ws;
  FitWindowsToColourRegions(img, windows, {}, fits, ws);
  ASSERT_EQ(fits.size(), 3u);
  EXPECT_EQ(windows[0], a);
  EXPECT_EQ(windows[1], cv::Rect(30, 40, 6, 6));  // clutter only
  EXPECT_EQ(fits[1].status, WindowFitStatus::kLowContrast);
  EXPECT_EQ(windows[2], b);
}

TEST(WindowFit, AWindowOnTwoColourRegionsGetsASecondFitOnTheOtherOne) {
  // A red and a yellow square in one large window on clutter: the first
  // fit takes the more conspicuous (red, farther from the clutter's green),
  // the second the other.
  cv::Mat img = Clutter({90, 70}, 5);
  const cv::Rect red(30, 26, 7, 7), yellow(40, 27, 6, 6);
  cv::rectangle(img, red, cv::Scalar(200, 30, 220), cv::FILLED);  // magenta-red
  cv::rectangle(img, yellow, cv::Scalar(0, 210, 230), cv::FILLED);
  const cv::Rect window(28, 24, 20, 12);
  WindowFitWorkspace ws;
  const WindowFitOptions o;
  const WindowFit first = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_EQ(first.status, WindowFitStatus::kFitted) << WindowFitStatusName(first.status);
  EXPECT_EQ(first.rect, red);
  EXPECT_EQ(first.reference, cv::Vec3b(200, 30, 220));
  const WindowFit second = FitSecondColourRegion(img, window, first.reference, o, ws);
  ASSERT_EQ(second.status, WindowFitStatus::kFitted) << WindowFitStatusName(second.status);
  EXPECT_EQ(second.rect, yellow);

  // Over a list: only fitted windows of at least second_fit_min_px a side.
  const std::vector<cv::Rect> zoom = {window, cv::Rect(31, 27, 3, 3), cv::Rect(5, 50, 20, 12)};
  std::vector<cv::Rect> fitted = zoom;
  std::vector<WindowFit> fits;
  FitWindowsToColourRegions(img, fitted, o, fits, ws);
  EXPECT_EQ(fits[1].status, WindowFitStatus::kFitted);      // a piece of the red square, 3 px
  EXPECT_EQ(fits[2].status, WindowFitStatus::kLowContrast);  // clutter only
  std::vector<cv::Rect> seconds;
  std::vector<int> second_of;
  FitSecondColourRegions(img, zoom, fits, o, seconds, second_of, ws);
  ASSERT_EQ(seconds.size(), 1u);
  EXPECT_EQ(seconds[0], yellow);
  EXPECT_EQ(second_of[0], 0);
  WindowFitOptions off = o;
  off.second_fit_min_px = 0;
  FitSecondColourRegions(img, zoom, fits, off, seconds, second_of, ws);
  EXPECT_TRUE(seconds.empty());
  EXPECT_TRUE(second_of.empty());
}

TEST(WindowFit, ASecondFitsLeakingHybridRegionKeepsItsFaceBoxToo) {
  // As above, with a dark blue patch (unlike the clutter, less conspicuous
  // than either square) touching the yellow square from below: the second
  // fit's hybrid region takes it in, reaching 10 px past the yellow face, so
  // the face's own box follows the hybrid box in the second windows.
  cv::Mat img = Clutter({90, 70}, 5);
  const cv::Rect red(30, 26, 7, 7), yellow(40, 27, 6, 6);
  cv::rectangle(img, red, cv::Scalar(200, 30, 220), cv::FILLED);
  cv::rectangle(img, yellow, cv::Scalar(0, 210, 230), cv::FILLED);
  cv::rectangle(img, cv::Rect(40, 33, 10, 10), kDarkBlue, cv::FILLED);
  const std::vector<cv::Rect> zoom = {cv::Rect(28, 24, 20, 12)};
  std::vector<cv::Rect> fitted = zoom;
  std::vector<WindowFit> fits;
  WindowFitWorkspace ws;
  WindowFitOptions o;
  FitWindowsToColourRegions(img, fitted, o, fits, ws);
  ASSERT_EQ(fits[0].status, WindowFitStatus::kFitted);
  EXPECT_EQ(fits[0].rect, red);
  EXPECT_FALSE(fits[0].face_alternative);
  std::vector<cv::Rect> seconds;
  std::vector<int> second_of;
  FitSecondColourRegions(img, zoom, fits, o, seconds, second_of, ws);
  ASSERT_EQ(seconds.size(), 2u);
  EXPECT_EQ(seconds[0], cv::Rect(40, 27, 10, 16));
  EXPECT_EQ(seconds[1], yellow);
  EXPECT_EQ(second_of, (std::vector<int>{0, 0}));
  o.max_hybrid_extension = -1;
  FitSecondColourRegions(img, zoom, fits, o, seconds, second_of, ws);
  ASSERT_EQ(seconds.size(), 1u);
  EXPECT_EQ(seconds[0], cv::Rect(40, 27, 10, 16));
}

TEST(WindowFit, ASecondFitDoesNotGrowItsSearchRegion) {
  // The second colour region (a yellow bar) runs out of the window's
  // search region: a first fit would grow S (step 5); the second is
  // unbounded instead.
  cv::Mat img = Clutter({120, 90}, 8);
  cv::rectangle(img, cv::Rect(50, 38, 4, 4), cv::Scalar(200, 30, 220), cv::FILLED);
  cv::rectangle(img, cv::Rect(50, 43, 60, 2), cv::Scalar(0, 210, 230), cv::FILLED);
  const cv::Rect window(49, 37, 6, 9);
  WindowFitWorkspace ws;
  const WindowFitOptions o;
  const WindowFit first = FitWindowToColourRegion(img, window, o, ws);
  ASSERT_EQ(first.status, WindowFitStatus::kFitted) << WindowFitStatusName(first.status);
  EXPECT_EQ(first.rect, cv::Rect(50, 38, 4, 4));
  const WindowFit second = FitSecondColourRegion(img, window, first.reference, o, ws);
  EXPECT_EQ(second.status, WindowFitStatus::kUnbounded) << WindowFitStatusName(second.status);
  EXPECT_EQ(second.rect, window);
}

TEST(WindowFit, BadInputsAndOptionsAreRefused) {
  const cv::Mat img = Clutter({40, 30}, 10);
  WindowFitWorkspace ws;
  EXPECT_THROW(FitWindowToColourRegion(cv::Mat(), cv::Rect(0, 0, 4, 4), {}, ws),
               std::invalid_argument);
  cv::Mat gray(30, 40, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(FitWindowToColourRegion(gray, cv::Rect(0, 0, 4, 4), {}, ws), std::invalid_argument);
  EXPECT_THROW(FitWindowToColourRegion(img, cv::Rect(38, 0, 4, 4), {}, ws), std::invalid_argument);
  EXPECT_THROW(FitWindowToColourRegion(img, cv::Rect(1, 1, 0, 4), {}, ws), std::invalid_argument);
  EXPECT_TRUE(WindowFitOptions{}.Check().empty());
  // Check() names the field a bad value is in.
  const auto names = [](const char* field, auto set) {
    WindowFitOptions o;
    set(o);
    return o.Check().find(field) != std::string::npos;
  };
  EXPECT_TRUE(names("tolerance", [](WindowFitOptions& o) { o.tolerance = 0; }));
  EXPECT_TRUE(names("growth_factor", [](WindowFitOptions& o) { o.growth_factor = 0.5; }));
  EXPECT_TRUE(names("foreground_contrast", [](WindowFitOptions& o) { o.foreground_contrast = -1; }));
  EXPECT_TRUE(names("max_hybrid_extension", [](WindowFitOptions& o) { o.max_hybrid_extension = 17; }));
  EXPECT_TRUE(names("max_hybrid_extension", [](WindowFitOptions& o) { o.max_hybrid_extension = std::nan(""); }));
  EXPECT_TRUE(names("faint_tolerance_ratio", [](WindowFitOptions& o) { o.faint_tolerance_ratio = 1; }));
  EXPECT_TRUE(names("faint_tolerance_ratio", [](WindowFitOptions& o) { o.faint_tolerance_ratio = -0.1; }));
  EXPECT_TRUE(names("faint_reach_px", [](WindowFitOptions& o) { o.faint_reach_px = -1; }));
  EXPECT_TRUE(names("faint_min_side_px", [](WindowFitOptions& o) { o.faint_min_side_px = 0; }));
  EXPECT_TRUE(names("min_region_px", [](WindowFitOptions& o) { o.min_region_px = 0; }));
  EXPECT_TRUE(names("min_fill_ratio", [](WindowFitOptions& o) { o.min_fill_ratio = 1.5; }));
  EXPECT_TRUE(names("min_fill_box_px", [](WindowFitOptions& o) { o.min_fill_box_px = 0; }));
  WindowFitOptions o;
  o.min_region_px = 0;
  std::vector<cv::Rect> windows = {cv::Rect(0, 0, 4, 4)};
  std::vector<WindowFit> fits;
  EXPECT_THROW(FitWindowsToColourRegions(img, windows, o, fits, ws), std::invalid_argument);
}

// Step 5b: a hybrid region that fills too little of its box is the
// foreground test leaking along the clutter, not a face with its figure:
// the plain region (the face) is kept. Holes count as filled (the row-span
// hull): a ring of two colours around clutter keeps its hybrid box.
TEST(WindowFit, AHybridRegionFillingLittleOfItsBoxFallsBackToThePlainOne) {
  const cv::Scalar kDarkBlue(120, 20, 20);  // unlike the clutter and the red
  cv::Mat img = Clutter({80, 60}, 5);
  const cv::Rect face(30, 20, 8, 8);
  cv::rectangle(img, face, kSignRed, cv::FILLED);
  // A staircase of dark blue 3x3 steps from the face's corner, each sharing
  // a corner pixel with the next: the hybrid region's box 24x24, its hull
  // about a quarter of it.
  for (int k = 0; k < 8; ++k) cv::rectangle(img, cv::Rect(37 + 2 * k, 27 + 2 * k, 3, 3), kDarkBlue, cv::FILLED);
  const cv::Rect leaked(30, 20, 24, 24);
  const cv::Rect window(30, 20, 6, 6);
  for (const bool row_mask_fill : {true, false}) {
    SCOPED_TRACE(row_mask_fill ? "row-mask fill" : "reference fill");
    WindowFitWorkspace ws;
    WindowFitOptions o;
    o.row_mask_fill = row_mask_fill;
    o.margin_factor = 4;  // S holds the whole staircase, its ring on the clutter
    WindowFit f = FitWindowToColourRegion(img, window, o, ws);
    ASSERT_EQ(f.status, WindowFitStatus::kFitted) << WindowFitStatusName(f.status);
    EXPECT_EQ(f.rect, face);
    EXPECT_EQ(f.region_px, face.area() - 1);  // the first step took the face's corner pixel
    o.min_fill_ratio = 0;
    f = FitWindowToColourRegion(img, window, o, ws);
    EXPECT_EQ(f.rect, leaked);
    // Under min_fill_box_px the test does not apply.
    o.min_fill_ratio = 0.45;
    o.min_fill_box_px = leaked.area() + 1;
    EXPECT_EQ(FitWindowToColourRegion(img, window, o, ws).rect, leaked);

    // A ring two pixels thick, red above and dark blue below, around
    // clutter: 144 of its box's 400 px (0.36), its hull the whole box.
    const cv::Mat clutter = Clutter({80, 60}, 6);
    cv::Mat ring_img = clutter.clone();
    const cv::Rect ring(30, 20, 20, 20), inside(32, 22, 16, 16);
    cv::rectangle(ring_img, ring, kSignRed, cv::FILLED);
    cv::rectangle(ring_img, cv::Rect(30, 30, 20, 10), kDarkBlue, cv::FILLED);
    clutter(inside).copyTo(ring_img(inside));
    WindowFitOptions r;
    r.row_mask_fill = row_mask_fill;
    const WindowFit g = FitWindowToColourRegion(ring_img, cv::Rect(28, 18, 6, 6), r, ws);
    ASSERT_EQ(g.status, WindowFitStatus::kFitted) << WindowFitStatusName(g.status);
    EXPECT_EQ(g.rect, ring);
    EXPECT_EQ(g.region_px, 20 * 20 - 16 * 16);
  }
}

// The row-mask fill (the default) and the reference pixel-by-pixel fill give
// the same fits, field by field: on clutter with signs, figures and faint
// patches of random colours, from windows of every size and place - at the
// image's corners (the last row's pixels, where a 16-pixel step would read
// past the image), in images wider than one 64-bit mask word, with growth,
// second fits, faint fits and the edge test.
TEST(WindowFit, RowMaskFillGivesTheReferenceFillsFits) {
  std::mt19937 rng(7);
  int compared = 0, fitted = 0, unbounded = 0, faint = 0, face = 0, wide = 0;
  for (const cv::Size size : {cv::Size(40, 30), cv::Size(160, 120), cv::Size(300, 90)}) {
    for (int image = 0; image < 6; ++image) {
      cv::Mat img = Clutter(size, rng());
      std::vector<cv::Point> points;
      std::uniform_int_distribution<int> colour(0, 255);
      for (int k = 0; k < size.area() / 150; ++k) {
        const int w = 2 + static_cast<int>(rng() % 30), h = 2 + static_cast<int>(rng() % 24);
        const cv::Rect box(static_cast<int>(rng() % size.width) - 2, static_cast<int>(rng() % size.height) - 2, w, h);
        const cv::Scalar c(colour(rng), colour(rng), colour(rng));
        if (rng() % 3 == 0)
          cv::circle(img, (box.tl() + box.br()) / 2, std::min(w, h) / 2, c, cv::FILLED);
        else
          cv::rectangle(img, box, c, cv::FILLED);
        if (rng() % 2 == 0)  // a figure inside, of a colour near the face's or not
          cv::rectangle(img, cv::Rect(box.x + w / 3, box.y + h / 3, std::max(1, w / 3), std::max(1, h / 3)),
                        rng() % 2 ? c + cv::Scalar(20, -15, 10) : cv::Scalar(colour(rng), colour(rng), colour(rng)),
                        cv::FILLED);
        const std::vector<cv::Point> outline = Outline(box & cv::Rect(0, 0, size.width, size.height));
        points.insert(points.end(), outline.begin(), outline.end());
      }
      std::sort(points.begin(), points.end(), [](const cv::Point& a, const cv::Point& b) {
        return a.y != b.y ? a.y < b.y : a.x < b.x;
      });
      points.erase(std::unique(points.begin(), points.end()), points.end());
      FeatureIntegral features;
      features.Build(points, size);
      for (int trial = 0; trial < 120; ++trial) {
        const int w = 1 + static_cast<int>(rng() % std::min(size.width, 40)),
                  h = 1 + static_cast<int>(rng() % std::min(size.height, 30));
        cv::Rect window(static_cast<int>(rng() % (size.width - w + 1)),
                        static_cast<int>(rng() % (size.height - h + 1)), w, h);
        if (trial % 10 == 0) window.x = size.width - w, window.y = size.height - h;  // the last row
        if (trial % 10 == 1) window.x = 0, window.y = 0;
        WindowFitOptions o;
        o.grow_on_low_contrast = trial % 3 == 0;
        o.max_growths = static_cast<int>(trial % 3);
        o.tolerance = 20 + static_cast<int>(rng() % 40);
        o.faint_tolerance_ratio = trial % 4 == 0 ? 0 : 0.6;
        o.margin_factor = trial % 5 == 0 ? 3.0 : 1.5;
        WindowFitOptions reference = o;
        reference.row_mask_fill = false;
        const FeatureIntegral* f = trial % 2 ? &features : nullptr;
        WindowFitWorkspace ws_rows, ws_ref;
        const auto same = [&](const WindowFit& a, const WindowFit& b) {
          ++compared;
          EXPECT_EQ(a.status, b.status);
          EXPECT_EQ(a.rect, b.rect);
          EXPECT_EQ(a.region_px, b.region_px);
          EXPECT_EQ(a.seed_contrast, b.seed_contrast);
          EXPECT_EQ(a.reference, b.reference);
          EXPECT_EQ(a.face_alternative, b.face_alternative);
          if (a.face_alternative && b.face_alternative) {
            EXPECT_EQ(a.face_rect, b.face_rect);
          }
          EXPECT_EQ(a.faint_alternative, b.faint_alternative);
          if (a.faint_alternative && b.faint_alternative) {
            EXPECT_EQ(a.faint_rect, b.faint_rect);
          }
          EXPECT_EQ(a.faint_face_alternative, b.faint_face_alternative);
          fitted += a.status == WindowFitStatus::kFitted;
          unbounded += a.status == WindowFitStatus::kUnbounded;
          faint += a.faint_alternative;
          face += a.face_alternative;
        };
        const WindowFit a = FitWindowToColourRegion(img, window, o, ws_rows, f);
        const WindowFit b = FitWindowToColourRegion(img, window, reference, ws_ref, f);
        same(a, b);
        if (a.rect.width > 64) ++wide;
        if (b.status == WindowFitStatus::kFitted)
          same(FitSecondColourRegion(img, window, b.reference, o, ws_rows, f),
               FitSecondColourRegion(img, window, b.reference, reference, ws_ref, f));
      }
    }
  }
  // The comparison covered every outcome.
  EXPECT_GT(compared, 2500);
  EXPECT_GT(fitted, 1000);
  EXPECT_GT(unbounded, 50);
  EXPECT_GT(faint, 20);
  EXPECT_GT(face, 100);
  EXPECT_GT(wide, 0);
}

}  // namespace
}  // namespace raven
