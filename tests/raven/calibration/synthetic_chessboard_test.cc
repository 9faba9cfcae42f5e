// Chessboards rendered through the simulated raven cameras calibrate back
// to those cameras: the simulated rig calibrated by chessboard.
#include "raven/calibration/synthetic_chessboard.h"

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "../testing/temp_dir.h"
#include "raven/calibration/chessboard_calibration.h"
#include "raven/calibration/crosshair_calibration.h"
#include "raven/sim/optics.h"
#include "synthetic_targets.h"

namespace raven::calibration {
namespace {

TEST(SyntheticChessboard, CalibratesBackToTheSimulatedCameras) {
  raven::testing::TempDir dir;
  const sim::SimulationOptions raven = sim::ScenarioOptions("raven");
  SyntheticChessboardOptions o;
  o.pairs = 24;
  o.aa = 2;  // speed; the corners stay well defined
  const double tolerance = 0.01;
  const SyntheticChessboardResult rendered = RenderChessboardPairs(raven, o, dir.path().string());
  EXPECT_EQ(rendered.pairs, o.pairs);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "left12.png"));
  ChessboardOptions c;
  c.square_m = o.square_m;
  const ChessboardResult r = CalibrateChessboard(ListChessboardPairs(dir.path().string()), c);
  EXPECT_GE(r.pairs_used, o.pairs * 2 / 3);
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_LT(r.epipolar_px, 0.3);
  ASSERT_TRUE(r.rig.calibration.has_value());
  EXPECT_NEAR(r.rig.baseline_m, raven.baseline_m, 0.01);
  // The fitted rig must range points seen through the TRUE cameras: the
  // thesis's 60 target positions (1.5-3 m), each camera's exact projection.
  const sim::SimCamera left(sim::IntrinsicsFromLens(160, 120, raven.left_lens),
                            raven.left_misalignment, cv::Point3d(-raven.baseline_m, 0, 0));
  const sim::SimCamera right(sim::IntrinsicsFromLens(160, 120, raven.right_lens), {},
                             cv::Point3d(0, 0, 0));
  std::vector<CrosshairSample> samples;
  for (const Eigen::Vector3d& p : testing::ThesisTargetGrid()) {
    CrosshairSample s;
    s.position_m = p;
    s.right_px = *right.Project(cv::Point3d(p.x(), p.y(), p.z()));
    s.left_px = *left.Project(cv::Point3d(p.x(), p.y(), p.z()));
    samples.push_back(s);
  }
  const auto geometry = MakeStereoGeometry(r.rig);
  const RelativeErrors e = MeasureRelativeErrors(samples, GeometryRanger(*geometry));
  EXPECT_EQ(e.targets, 60);
  // 24 poses at 2 x 2 samples keep the test quick; 40 poses at 4 x 4 (the
  // CLI's defaults) measured 0.08-0.29 % over three seeds. What remains is
  // mostly the calibrated right camera's own orientation, a fraction of a
  // degree off the surveyed frame: boards that both cameras of a 0.5 m
  // baseline see whole stay in the middle of the 160 x 120 views.
  std::printf("chessboard rig: x %.3f %%, y %.3f %%, z %.3f %%\n", 100 * e.x, 100 * e.y, 100 * e.z);
  EXPECT_LT(e.x, tolerance);
  EXPECT_LT(e.y, tolerance);
  EXPECT_LT(e.z, tolerance);
}

TEST(SyntheticChessboard, RefusesBadOptions) {
  SyntheticChessboardOptions o;
  o.pairs = 0;
  EXPECT_NE(o.Check().find("pairs"), std::string::npos);
  EXPECT_THROW(RenderChessboardPairs(sim::ScenarioOptions("raven"), o, "/tmp/unused"),
               std::invalid_argument);
}

}  // namespace
}  // namespace raven::calibration
