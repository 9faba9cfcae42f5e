// Depth mapping of corresponded windows (thesis 3.7, 4.3.2, A.4): the
// window centre's x, y, z from its disparity (eqs. 3-7, 3-12, 3-19 through
// the view-angle model, or the rectified OpenCV model when the rig has a
// calibration), the window's width and height at that range, and the
// rejection of road-surface targets and of points outside world limits.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "raven/core/stereo_geometry.h"

namespace raven {

struct DepthMappingOptions {
  // Road-surface rejection (4.3.2): a window whose TOP edge lies less than
  // this above the ground plane is a marking on the road, not an obstacle.
  // Metres. Needs the rig's camera_height_m; skipped without it. The margin
  // must exceed the height error of a one-pixel disparity error on a marking
  // at mid range (about 0.5 m at 160x120); measured on the `raven` drive:
  // phantoms per frame 6.6 at 0.25 m, 3.5 at 0.5 m, 1.5 at 0.8 m, with the
  // targets' confidence unchanged. Obstacles lower than this are not reported.
  bool reject_road_surface = true;
  double road_surface_max_height_m = 0.8;
  // World limits (A.4, Figure A.10): keep x in [-max_abs_x_m, max_abs_x_m],
  // z in [min_z_m, max_z_m], y <= max_y_m (metres, thesis frame).
  double min_z_m = 0.5;    // below the rig's near range (the thesis: 0.5 m)
  double max_z_m = 250.0;  // beyond this one pixel of disparity is most of the range
  double max_abs_x_m = 40.0;
  double max_y_m = 20.0;
  // The far world limit in the disparity itself: at or below this, pixels,
  // a window's range is not known (one pixel of disparity error is more
  // than all of it), so the window is outside the world. At 1 px the limit
  // is f s / 1 px: 74 m for the 160x120 raven rig, 550 m for the hd one.
  // Measured on the raven drives (seeds 1-3): phantoms per frame 3.01 ->
  // 1.27-1.67 for a limit of 70-80 m, the targets' confidence unchanged; 0:
  // off. The limit itself is outside: a band matched exactly at a whole
  // shift is pixel-locked (the interpolated error's minimum on its kink
  // there, its true shift anywhere within half a pixel), and the far
  // background beyond the limit (0.6-0.97 px) matched exactly at 1 px made
  // a quarter of the phantoms left: 0.94 -> 0.72 per frame with the
  // calibrated rig (0.98 -> 0.75 nominal), every target's confidence
  // unchanged.
  double min_disparity_px = 1.0;
  // The world limit under the road (A.4's y limit, from beneath; needs the
  // rig's camera_height_m): nothing stands under the road, so a window
  // whose bottom edge, raised by this many pixels, still lies below the
  // ground plane at the window's range is outside the world - a patch of
  // road or verge matched at too small a disparity, which puts it farther
  // away and so lower than the road at its rows. The tolerance is in
  // pixels since a standing object's bottom edge is off by a pixel of box
  // at any range (metres grow with the range). Measured on the `raven`
  // drives (seeds 1-3; phantoms per frame, targets' confidence): off 1.61,
  // 0.932; 2 px 1.38; 1 px 1.14, 0.932; 0.5 px 1.05, 0.928 (the vehicle
  // 1.00 -> 0.98). 0: off.
  double below_ground_px = 1.0;
  // The world limit over the road (A.4's y limit, from above; needs the
  // rig's camera_height_m): a window whose bottom edge lies higher than
  // this above the ground plane is outside the world. Nothing that high
  // over the road stands in a vehicle's way - road vehicles are at most
  // about 4 m tall and bridges clear 4.5 m - while what is up there at
  // 160x120 is mostly tree crowns and the sky between them, whose band
  // matches at the trees' disparity (a phantom: a patch of sky reported
  // at the trees' range). A sign stands at 2-2.75 m, a truck's box is on
  // its wheels. The Stop&Go baseline crops at 6 m above the rig
  // (stopgo::ValidationOptions::max_y_m). Measured (seeds 1-3 at 160x120
  // with each seed's calibrated rig; phantoms per frame): off 0.37; 6 m
  // 0.27; 4.5 m 0.17; 3.5 m 0.13; every target's confidence and error the
  // same at each (the mean of targets 0.969). The hd drive: 3.08 off, 1.03
  // at 4.5 m, 0.67 at 3.5 m, confidences and errors the same. 4.5 m keeps
  // whatever a road vehicle can hit. <= 0: off.
  double max_height_m = 4.5;
  std::string Check() const;
};

enum class RangeStatus {
  kOk,
  kParallelRays,  // zero disparity: at infinity
  kBehindRig,     // negative disparity
  kRoadSurface,   // the window lies on the ground (4.3.2)
  kOutsideWorld,  // outside the world limits (A.4)
};
const char* RangeStatusName(RangeStatus status);

struct MappedWindow {
  RangeStatus status = RangeStatus::kOk;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // window centre, thesis frame
  double width_m = 0, height_m = 0;                      // the window's size at that range
  bool ok() const { return status == RangeStatus::kOk; }
};

// Maps one right-image window (pixels, [x, y, w, h]) at a disparity (pixels
// of the matched images) into the world. The window covers pixel centres
// x .. x + w - 1, so its edges are at x - 1/2 and x + w - 1/2.
MappedWindow MapWindow(const StereoGeometry& geometry, const cv::Rect2d& window,
                       double disparity_px, const DepthMappingOptions& options);

}  // namespace raven
