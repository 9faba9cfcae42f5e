#include "raven/range/depth_mapping.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace raven {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Rig ThesisRig() {
  Rig rig;  // 160x120, 57x41 degrees, 0.5 m baseline
  rig.camera_height_m = 1.5;
  return rig;
}

double Fx(const Rig& rig) { return 0.5 * rig.image_width / std::tan(0.5 * rig.hfov_deg * kDeg); }
double Fy(const Rig& rig) { return 0.5 * rig.image_height / std::tan(0.5 * rig.vfov_deg * kDeg); }

TEST(DepthMapping, WindowCentreAndSizeAtItsRange) {
  const Rig rig = ThesisRig();
  const ViewAngleStereo geometry(rig);
  const double d = 3.7;
  const cv::Rect2d window(70, 30, 9, 6);
  const MappedWindow r = MapWindow(geometry, window, d, DepthMappingOptions{});
  ASSERT_TRUE(r.ok()) << RangeStatusName(r.status);
  const double z = Fx(rig) * rig.baseline_m / d;
  EXPECT_NEAR(r.position_m.z(), z, 1e-9);
  // Pinhole: size = pixels * z / f (the ideal view-angle model is one).
  EXPECT_NEAR(r.width_m, 9 * z / Fx(rig), 1e-9);
  EXPECT_NEAR(r.height_m, 6 * z / Fy(rig), 1e-9);
  const double cx = 0.5 * (rig.image_width - 1), cy = 0.5 * (rig.image_height - 1);
  EXPECT_NEAR(r.position_m.x(), (74 - cx) * z / Fx(rig), 1e-9);
  EXPECT_NEAR(r.position_m.y(), -(32.5 - cy) * z / Fy(rig), 1e-9);
}

TEST(DepthMapping, RoadMarkingsAreRejected) {
  const Rig rig = ThesisRig();
  const ViewAngleStereo geometry(rig);
  // A flat window on the ground 10 m ahead: rows below the horizon.
  const double z = 10.0, d = Fx(rig) * rig.baseline_m / z;
  const double cy = 0.5 * (rig.image_height - 1);
  const double ground_row = cy + 1.5 * Fy(rig) / z;  // y = -1.5 m
  const cv::Rect2d marking(60, ground_row - 1, 20, 2);
  EXPECT_EQ(MapWindow(geometry, marking, d, DepthMappingOptions{}).status, RangeStatus::kRoadSurface);
  // The same window without a known camera height is kept.
  Rig unknown = rig;
  unknown.camera_height_m.reset();
  const ViewAngleStereo no_height(unknown);
  EXPECT_TRUE(MapWindow(no_height, marking, d, DepthMappingOptions{}).ok());
  // A sign 2 m up is not road surface.
  const cv::Rect2d sign(60, cy - 0.6 * Fy(rig) / z - 3, 6, 6);
  EXPECT_TRUE(MapWindow(geometry, sign, d, DepthMappingOptions{}).ok());
}

TEST(DepthMapping, NamedEdgeCases) {
  const ViewAngleStereo geometry(ThesisRig());
  const cv::Rect2d window(70, 30, 9, 6);
  EXPECT_EQ(MapWindow(geometry, window, 0.0, {}).status, RangeStatus::kParallelRays);
  EXPECT_EQ(MapWindow(geometry, window, -1.0, {}).status, RangeStatus::kBehindRig);
  DepthMappingOptions near_limit;
  near_limit.max_z_m = 20;
  EXPECT_EQ(MapWindow(geometry, window, 1.0, near_limit).status, RangeStatus::kOutsideWorld);
  EXPECT_EQ(MapWindow(geometry, window, 500.0, {}).status, RangeStatus::kOutsideWorld);
}

// At or below one pixel of disparity (74 m for this rig) a window is beyond
// the world: its range is not known (exactly 1 px is a pixel-locked match
// of something anywhere within half a pixel of it). Just above, it is kept;
// with the limit off, a far window is ranged.
TEST(DepthMapping, SubPixelDisparityIsBeyondTheWorld) {
  const ViewAngleStereo geometry(ThesisRig());
  const cv::Rect2d window(70, 56, 9, 6);  // near the horizon: inside the other limits at 150 m
  EXPECT_EQ(MapWindow(geometry, window, 0.9, {}).status, RangeStatus::kOutsideWorld);
  EXPECT_EQ(MapWindow(geometry, window, 1.0, {}).status, RangeStatus::kOutsideWorld);
  EXPECT_TRUE(MapWindow(geometry, window, 1.001, {}).ok());
  EXPECT_TRUE(MapWindow(geometry, window, 1.1, {}).ok());
  DepthMappingOptions off;
  off.min_disparity_px = 0;
  const MappedWindow far = MapWindow(geometry, window, 0.5, off);
  ASSERT_TRUE(far.ok());
  EXPECT_GT(far.position_m.z(), 140.0);
}

// A window standing on the road 10 m ahead has its bottom edge on the
// ground row; the same window matched at half the disparity (20 m) would
// reach far under the road there and is outside the world. One pixel of
// box below the ground is tolerated; two are not.
TEST(DepthMapping, NothingStandsUnderTheRoad) {
  const Rig rig = ThesisRig();
  const ViewAngleStereo geometry(rig);
  const double z = 10.0, d = Fx(rig) * rig.baseline_m / z;
  const double cy = 0.5 * (rig.image_height - 1);
  const double ground_row = cy + 1.5 * Fy(rig) / z;  // the pixel row whose centre is on the ground
  // 20 rows tall (1.25 m at 10 m: above the road margin), the bottom edge
  // (pixel edge, MapWindow's convention) at bottom_edge.
  const auto standing = [&](double bottom_edge) { return cv::Rect2d(60, bottom_edge + 0.5 - 20, 6, 20); };
  EXPECT_TRUE(MapWindow(geometry, standing(ground_row), d, {}).ok());
  EXPECT_TRUE(MapWindow(geometry, standing(ground_row + 0.9), d, {}).ok()) << "a pixel of box error";
  EXPECT_EQ(MapWindow(geometry, standing(ground_row + 2), d, {}).status, RangeStatus::kOutsideWorld);
  EXPECT_EQ(MapWindow(geometry, standing(ground_row), d / 2, {}).status, RangeStatus::kOutsideWorld)
      << "too small a disparity: farther than the road at its bottom row";
  DepthMappingOptions off;
  off.below_ground_px = 0;
  EXPECT_TRUE(MapWindow(geometry, standing(ground_row), d / 2, off).ok());
  DepthMappingOptions lenient;
  lenient.below_ground_px = 3;
  EXPECT_TRUE(MapWindow(geometry, standing(ground_row + 2), d, lenient).ok());
  // Without a known camera height there is no ground to be under.
  Rig unknown = rig;
  unknown.camera_height_m.reset();
  EXPECT_TRUE(MapWindow(ViewAngleStereo(unknown), standing(ground_row), d / 2, {}).ok());
}

// Nothing whose bottom edge is more than max_height_m (4.5 m) over the road
// is in a vehicle's way: a window 5 m up (a tree crown, the sky between two
// crowns) is outside the world, one 4 m up is kept, and so is a tall object
// standing on the road, whatever its top.
TEST(DepthMapping, NothingHighOverTheRoadIsInTheWay) {
  const Rig rig = ThesisRig();
  const ViewAngleStereo geometry(rig);
  const double z = 10.0, d = Fx(rig) * rig.baseline_m / z;
  const double cy = 0.5 * (rig.image_height - 1);
  // A window 6 px tall whose bottom edge (pixel edge) is `height` metres
  // above the ground at 10 m.
  const auto at_height = [&](double height) {
    const double bottom_edge = cy - (height - 1.5) * Fy(rig) / z;
    return cv::Rect2d(60, bottom_edge + 0.5 - 6, 6, 6);
  };
  EXPECT_EQ(MapWindow(geometry, at_height(5.0), d, {}).status, RangeStatus::kOutsideWorld);
  EXPECT_TRUE(MapWindow(geometry, at_height(4.0), d, {}).ok());
  const double ground_row = cy + 1.5 * Fy(rig) / z;
  const cv::Rect2d tall(60, ground_row - 100, 6, 100);  // 6 m tall, standing on the road
  EXPECT_TRUE(MapWindow(geometry, tall, d, {}).ok());
  DepthMappingOptions off;
  off.max_height_m = 0;
  EXPECT_TRUE(MapWindow(geometry, at_height(5.0), d, off).ok());
  DepthMappingOptions higher;
  higher.max_height_m = 6;
  EXPECT_TRUE(MapWindow(geometry, at_height(5.0), d, higher).ok());
  // Without a known camera height there is no road to be over.
  Rig unknown = rig;
  unknown.camera_height_m.reset();
  EXPECT_TRUE(MapWindow(ViewAngleStereo(unknown), at_height(5.0), d, {}).ok());
}

TEST(DepthMapping, OptionsCheckNamesTheField) {
  DepthMappingOptions o;
  o.max_z_m = 0.1;
  EXPECT_NE(o.Check().find("max_z_m"), std::string::npos);
  DepthMappingOptions d;
  d.min_disparity_px = -1;
  EXPECT_NE(d.Check().find("min_disparity_px"), std::string::npos);
  DepthMappingOptions g;
  g.below_ground_px = -1;
  EXPECT_NE(g.Check().find("below_ground_px"), std::string::npos);
  DepthMappingOptions h;
  h.max_height_m = std::nan("");
  EXPECT_NE(h.Check().find("max_height_m"), std::string::npos);
}

}  // namespace
}  // namespace raven
