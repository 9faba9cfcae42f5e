// Data validation (A.4, Figures A.8-A.10) on synthetic point sets with
// known geometry: an ideal pinhole rig (f = 600 px, s = 0.5 m, camera
// 1.5 m above a flat road) sees road features, objects standing on the
// road, and wrong matches of road pixels (too small a disparity, as A.3's
// minimum-disparity pairing makes them when the true partner is missing:
// Figure A.7), which land below the road.
#include "raven/stopgo/validation.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "stopgo_test_util.h"

namespace raven::stopgo {
namespace {

constexpr double kF = 600, kS = 0.5, kCx = 319.5, kCy = 239.5, kCameraHeight = 1.5;

enum class Kind { kGround, kObject, kBelow };

struct Scene {
  std::vector<FeaturePoint> points;
  std::vector<Kind> kind;
  int count(Kind k) const { return static_cast<int>(std::count(kind.begin(), kind.end(), k)); }
};

// The pixel and integer disparity of a world point, as the matcher sees it.
FeaturePoint Observe(double x, double y, double z, double disparity_scale = 1.0) {
  const int u = static_cast<int>(std::lround(kCx + kF * x / z));
  const int v = static_cast<int>(std::lround(kCy - kF * y / z));
  const int d = std::max(1, static_cast<int>(std::lround(disparity_scale * kF * kS / z)));
  return test::PinholePoint(u, v, d, kF, kS, kCx, kCy);
}

Scene MakeScene(uint32_t seed, int ground = 300, int objects = 600, int below = 60) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-5, 5), uz_ground(5, 40), uz_object(8, 30), uy(-1.0, 3.0),
      scale(0.25, 0.8);
  Scene s;
  for (int i = 0; i < ground; ++i) {
    s.points.push_back(Observe(ux(rng), -kCameraHeight, uz_ground(rng)));
    s.kind.push_back(Kind::kGround);
  }
  for (int i = 0; i < objects; ++i) {
    s.points.push_back(Observe(ux(rng), uy(rng), uz_object(rng)));
    s.kind.push_back(Kind::kObject);
  }
  for (int i = 0; i < below; ++i) {
    // A road pixel matched at 25-80 % of its true disparity: too far, too low.
    s.points.push_back(Observe(ux(rng), -kCameraHeight, uz_ground(rng), scale(rng)));
    s.kind.push_back(Kind::kBelow);
  }
  return s;
}

// How many points of each kind survived (points are matched by identity of
// their fields; the filter keeps the order).
struct Survivors {
  int ground = 0, object = 0, below = 0;
};

Survivors Count(const Scene& before, const std::vector<FeaturePoint>& after) {
  Survivors s;
  size_t j = 0;
  for (size_t i = 0; i < before.points.size() && j < after.size(); ++i) {
    const FeaturePoint& a = before.points[i];
    const FeaturePoint& b = after[j];
    if (a.column == b.column && a.row == b.row && a.disparity_px == b.disparity_px && a.y_m == b.y_m) {
      ++j;
      if (before.kind[i] == Kind::kGround) ++s.ground;
      if (before.kind[i] == Kind::kObject) ++s.object;
      if (before.kind[i] == Kind::kBelow) ++s.below;
    }
  }
  return s;
}

ValidationOptions WideWorld() {
  ValidationOptions o;
  o.max_abs_x_m = 100;
  o.max_y_m = 100;
  o.min_z_m = 0.1;
  o.max_z_m = 1000;
  return o;
}

TEST(StopGoValidation, TheSceneHasErrorsBelowTheRoad) {
  const Scene s = MakeScene(1);
  for (size_t i = 0; i < s.points.size(); ++i) {
    if (s.kind[i] == Kind::kBelow) {
      EXPECT_LT(s.points[i].y_m, -1.7);
    }
    if (s.kind[i] == Kind::kObject) {
      EXPECT_GT(s.points[i].y_m, -1.1);
    }
  }
}

TEST(StopGoValidation, FirstPeakIsTheGroundAndWhatIsBelowGoes) {
  const Scene s = MakeScene(1);
  std::vector<FeaturePoint> points = s.points;
  ValidationOptions options = WideWorld();
  options.ground_clearance_m = 0;  // the thesis: only what is below
  ValidationWorkspace ws;
  const ValidationResult r = ValidatePoints(points, options, ws);
  ASSERT_TRUE(r.ground_found);
  EXPECT_NEAR(r.ground_y_m, -kCameraHeight, 0.05);
  EXPECT_GT(r.bin_m, 0.0);
  const Survivors left = Count(s, points);
  EXPECT_EQ(left.below, 0);
  EXPECT_EQ(left.object, s.count(Kind::kObject));
  EXPECT_EQ(left.ground, s.count(Kind::kGround));
  EXPECT_EQ(r.removed_ground, s.count(Kind::kBelow));
  EXPECT_EQ(r.kept, static_cast<int>(points.size()));
}

TEST(StopGoValidation, GroundClearanceAlsoRemovesTheRoadSurface) {
  const Scene s = MakeScene(2);
  std::vector<FeaturePoint> points = s.points;
  ValidationOptions options = WideWorld();
  options.ground_clearance_m = 0.3;
  ValidationWorkspace ws;
  const ValidationResult r = ValidatePoints(points, options, ws);
  ASSERT_TRUE(r.ground_found);
  const Survivors left = Count(s, points);
  EXPECT_EQ(left.below, 0);
  EXPECT_EQ(left.ground, 0);
  EXPECT_EQ(left.object, s.count(Kind::kObject));  // objects start 0.5 m above the road
}

// Figure A.9, undersized bins: "peaks go unnoticed". At 2 mm the road's
// 300 points spread over ~100 bins of a few points each; no bin stands out
// and the errors below the road stay.
TEST(StopGoValidation, UndersizedBinsMissTheGround) {
  const Scene s = MakeScene(3);
  std::vector<FeaturePoint> points = s.points;
  ValidationOptions options = WideWorld();
  options.ground_clearance_m = 0;
  options.height_bin_m = 0.002;
  ValidationWorkspace ws;
  const ValidationResult r = ValidatePoints(points, options, ws);
  const Survivors left = Count(s, points);
  EXPECT_TRUE(!r.ground_found || std::abs(r.ground_y_m + kCameraHeight) > 0.2);
  EXPECT_GT(left.below, s.count(Kind::kBelow) / 2);
}

// Figure A.9, oversized bins: "extraneous peaks". At 3 m one bin pools the
// road with the errors below it and the objects on it; its "ground" is a
// metre and more off, and the cut lands in the wrong place.
TEST(StopGoValidation, OversizedBinsMisplaceTheGround) {
  const Scene s = MakeScene(3);
  std::vector<FeaturePoint> points = s.points;
  ValidationOptions options = WideWorld();
  options.ground_clearance_m = 0;
  options.height_bin_m = 3.0;
  ValidationWorkspace ws;
  const ValidationResult r = ValidatePoints(points, options, ws);
  ASSERT_TRUE(r.ground_found);
  EXPECT_GT(std::abs(r.ground_y_m + kCameraHeight), 0.5);
  const Survivors left = Count(s, points);
  EXPECT_TRUE(left.below > 0 || left.object < s.count(Kind::kObject) || left.ground < s.count(Kind::kGround));
}

// The automatic bin avoids both, over several scenes and sizes.
TEST(StopGoValidation, AutomaticBinFindsTheGroundEveryTime) {
  for (uint32_t seed = 1; seed <= 8; ++seed) {
    for (int scale : {1, 4}) {
      const Scene s = MakeScene(seed, 100 * scale, 200 * scale, 20 * scale);
      std::vector<FeaturePoint> points = s.points;
      ValidationOptions options = WideWorld();
      options.ground_clearance_m = 0;
      ValidationWorkspace ws;
      const ValidationResult r = ValidatePoints(points, options, ws);
      ASSERT_TRUE(r.ground_found) << "seed " << seed << " scale " << scale;
      EXPECT_NEAR(r.ground_y_m, -kCameraHeight, 0.1) << "seed " << seed << " bin " << r.bin_m;
      const Survivors left = Count(s, points);
      EXPECT_EQ(left.below, 0) << "seed " << seed << " bin " << r.bin_m;
      EXPECT_EQ(left.object, s.count(Kind::kObject)) << "seed " << seed;
    }
  }
}

TEST(StopGoValidation, AutomaticBinIsTheHeightResolution) {
  ValidationOptions options;
  options.min_auto_bin_m = 0.001;
  options.max_auto_bin_m = 10;
  ValidationWorkspace ws;
  // |y| / d: 0.2 m for every point at -2 m with disparity 10.
  std::vector<FeaturePoint> points(101);
  for (FeaturePoint& p : points) {
    p.y_m = -2;
    p.disparity_px = 10;
  }
  EXPECT_NEAR(AutomaticHeightBin(points, options, ws), 0.2, 1e-6);
  // The median, not the mean: a few far points do not widen it.
  for (int i = 0; i < 40; ++i) points[static_cast<size_t>(i)].disparity_px = 1;
  EXPECT_NEAR(AutomaticHeightBin(points, options, ws), 0.2, 1e-6);
  for (int i = 40; i < 60; ++i) points[static_cast<size_t>(i)].disparity_px = 1;
  EXPECT_NEAR(AutomaticHeightBin(points, options, ws), 2.0, 1e-6);
  // Clamped to the bounds.
  options.max_auto_bin_m = 0.15;
  EXPECT_DOUBLE_EQ(AutomaticHeightBin(points, options, ws), 0.15);
  for (FeaturePoint& p : points) p.y_m = 0;
  options.min_auto_bin_m = 0.03;
  EXPECT_DOUBLE_EQ(AutomaticHeightBin(points, options, ws), 0.03);
  EXPECT_DOUBLE_EQ(AutomaticHeightBin({}, options, ws), options.max_auto_bin_m);
}

TEST(StopGoValidation, FirstSignificantPeak) {
  EXPECT_EQ(FirstSignificantPeak({0, 5, 3}, 1), 1);
  EXPECT_EQ(FirstSignificantPeak({3, 10, 2, 20, 1}, 5), 1);
  EXPECT_EQ(FirstSignificantPeak({3, 4, 2, 20, 1}, 5), 3);   // 4 is a peak, but too small
  EXPECT_EQ(FirstSignificantPeak({2, 5, 5, 1}, 1), 1);       // a plateau counts from its first bin
  EXPECT_EQ(FirstSignificantPeak({5, 5, 7, 1}, 1), 2);       // ... unless it rises after it
  EXPECT_EQ(FirstSignificantPeak({1, 2, 3, 9}, 1), 3);       // the last bin can be the peak
  EXPECT_EQ(FirstSignificantPeak({9, 2}, 1), 0);
  EXPECT_EQ(FirstSignificantPeak({1, 1, 1}, 2), -1);
  EXPECT_EQ(FirstSignificantPeak({}, 1), -1);
}

TEST(StopGoValidation, WorldLimitsCropEachAxis) {
  ValidationOptions options;
  options.remove_below_ground = false;
  options.max_abs_x_m = 10;
  options.min_z_m = 2;
  options.max_z_m = 50;
  options.max_y_m = 4;
  auto at = [](float x, float y, float z) {
    FeaturePoint p;
    p.x_m = x;
    p.y_m = y;
    p.z_m = z;
    p.disparity_px = 10;
    return p;
  };
  std::vector<FeaturePoint> points = {at(0, 0, 10),   at(-10, 0, 10), at(10.5f, 0, 10), at(-11, 0, 10),
                                      at(0, 4, 10),   at(0, 4.1f, 10), at(0, -50, 10),  at(0, 0, 1.9f),
                                      at(0, 0, 50.5f), at(0, 0, 2)};
  ValidationWorkspace ws;
  const ValidationResult r = ValidatePoints(points, options, ws);
  EXPECT_EQ(r.input, 10);
  EXPECT_EQ(r.removed_world, 5);
  EXPECT_EQ(r.removed_ground, 0);
  ASSERT_EQ(points.size(), 5u);
  EXPECT_FLOAT_EQ(points[1].x_m, -10);  // order kept
  EXPECT_FLOAT_EQ(points[3].y_m, -50);  // no floor without the ground histogram
}

TEST(StopGoValidation, EmptyAndDegenerateInputs) {
  std::vector<FeaturePoint> none;
  ValidationWorkspace ws;
  const ValidationResult r = ValidatePoints(none, ValidationOptions{}, ws);
  EXPECT_EQ(r.kept, 0);
  EXPECT_FALSE(r.ground_found);
  // A handful of points, all at one height: a one-bin histogram whose bin
  // is too small to be a peak.
  std::vector<FeaturePoint> few(3, test::PinholePoint(320, 300, 20));
  const ValidationResult f = ValidatePoints(few, ValidationOptions{}, ws);
  EXPECT_FALSE(f.ground_found);
  EXPECT_EQ(f.kept, 3);
}

TEST(StopGoValidation, OptionsCheckNamesTheField) {
  ValidationOptions o;
  EXPECT_EQ(o.Check(), "");
  o.height_bin_m = -1;
  EXPECT_THAT(o.Check(), ::testing::HasSubstr("height_bin_m"));
  o = {};
  o.max_z_m = o.min_z_m;
  EXPECT_THAT(o.Check(), ::testing::HasSubstr("max_z_m"));
  o = {};
  o.min_peak_share = 2;
  EXPECT_THAT(o.Check(), ::testing::HasSubstr("min_peak_share"));
  o = {};
  o.max_auto_bin_m = 0.001;
  EXPECT_THAT(o.Check(), ::testing::HasSubstr("max_auto_bin_m"));
  std::vector<FeaturePoint> points;
  ValidationWorkspace ws;
  EXPECT_THROW(ValidatePoints(points, o, ws), std::invalid_argument);
}

}  // namespace
}  // namespace raven::stopgo
