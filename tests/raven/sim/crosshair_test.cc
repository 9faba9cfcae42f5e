// The cross-hair calibration set-up of thesis 4.5 / Figure 4.11: 60
// frames, one black cross per frame at 3 horizontal x 4 depth x 5 height
// positions, seen through the raven (distorted) optics.
#include <cmath>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "raven/sim/scenario.h"
#include "raven/sim/simulate.h"

namespace raven::sim {
namespace {

TEST(CrosshairTest, SixtyFramesOneCrossEachCoveringTheGrid) {
  SimulationOptions o = ScenarioOptions("crosshair");
  ASSERT_EQ(o.frames, 60);
  EXPECT_EQ(o.scene, SceneKind::kCrosshair);
  EXPECT_DOUBLE_EQ(o.right_lens.k1, ScenarioOptions("raven").right_lens.k1);  // raven optics
  o.aa = 1;  // the truth does not depend on anti-aliasing; keeps the test quick
  Simulator sim(o);
  RenderedStereoFrame f;
  std::set<std::tuple<int, int, int>> grid;
  std::set<double> depths;
  std::set<std::string> ids;
  for (int frame = 0; frame < 60; ++frame) {
    sim.Render(frame, &f);
    ASSERT_EQ(f.truth.objects.size(), 1u) << "frame " << frame;
    const TruthObject& t = f.truth.objects[0];
    EXPECT_EQ(t.label, "crosshair");
    ids.insert(t.id);
    const CrosshairTarget target = CrosshairTargetForFrame(o, frame);
    grid.insert({target.horizontal, target.depth, target.height});
    depths.insert(target.centre_in_rig_m.z);
    // Fully visible: the cross centre and extent, exactly.
    EXPECT_NEAR(t.position_m[0], target.centre_in_rig_m.x, 1e-9) << frame;
    EXPECT_NEAR(t.position_m[1], target.centre_in_rig_m.y, 1e-9) << frame;
    EXPECT_NEAR(t.position_m[2], target.centre_in_rig_m.z, 1e-9) << frame;
    EXPECT_NEAR(t.size_m[0], kCrosshairExtentM, 1e-9) << frame;
    EXPECT_NEAR(t.size_m[1], kCrosshairExtentM, 1e-9) << frame;
    // The disparity is that of the true (distorted, misaligned) cameras.
    const auto ur = sim.right_camera().Project(target.centre_in_rig_m);
    const auto ul = sim.left_camera().Project(target.centre_in_rig_m);
    ASSERT_TRUE(ur && ul);
    EXPECT_NEAR(t.disparity_px, ul->x - ur->x, 1e-9);
    // The box holds the centre and is about the cross's projected size.
    EXPECT_GE(ur->x, t.bbox.x - 0.5);
    EXPECT_LE(ur->x, t.bbox.x + t.bbox.w - 0.5);
    EXPECT_GE(ur->y, t.bbox.y - 0.5);
    EXPECT_LE(ur->y, t.bbox.y + t.bbox.h - 0.5);
    const double expected_px = sim.right_camera().intrinsics().fx * kCrosshairExtentM /
                               target.centre_in_rig_m.z;
    EXPECT_NEAR(t.bbox.w, expected_px, 0.35 * expected_px + 2) << frame;
    // It is dark on a light card in the image.
    const cv::Rect box(static_cast<int>(t.bbox.x), static_cast<int>(t.bbox.y),
                       static_cast<int>(t.bbox.w), static_cast<int>(t.bbox.h));
    const cv::Vec3b centre = f.right.at<cv::Vec3b>(static_cast<int>(std::lround(ur->y)),
                                                   static_cast<int>(std::lround(ur->x)));
    EXPECT_LT(centre[1], 110) << frame;
    EXPECT_GT(cv::mean(f.right(box))[1], centre[1]) << frame;
  }
  EXPECT_EQ(grid.size(), 60u);
  EXPECT_EQ(ids.size(), 60u);
  EXPECT_EQ(depths, (std::set<double>{1.5, 2.0, 2.5, 3.0}));
}

TEST(CrosshairTest, SpreadOverMostOfTheView) {
  const SimulationOptions o = ScenarioOptions("crosshair");
  Simulator sim(o);
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
  for (int frame = 0; frame < 60; ++frame) {
    const auto uv = sim.right_camera().Project(CrosshairTargetForFrame(o, frame).centre_in_rig_m);
    ASSERT_TRUE(uv);
    u_min = std::min(u_min, uv->x);
    u_max = std::max(u_max, uv->x);
    v_min = std::min(v_min, uv->y);
    v_max = std::max(v_max, uv->y);
  }
  EXPECT_GT(u_max - u_min, 0.5 * o.width);
  EXPECT_GT(v_max - v_min, 0.5 * o.height);
}

TEST(CrosshairTest, NeedsExactlySixtyFrames) {
  SimulationOptions o = ScenarioOptions("crosshair");
  o.frames = 59;
  EXPECT_NE(o.Check().find("frames"), std::string::npos);
  EXPECT_THROW(CrosshairTargetForFrame(o, 60), std::invalid_argument);
}

}  // namespace
}  // namespace raven::sim
