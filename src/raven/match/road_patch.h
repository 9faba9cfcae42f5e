// The road-patch test (beyond the thesis): tells a patch of road from a
// standing object by how its disparity changes from row to row.
//
// Why: the road-surface rejection of 4.3.2 (DepthMappingOptions) reads one
// disparity per window and drops windows whose top edge lies near the
// ground. A patch of road matched at the disparity of its lower rows looks,
// by that one number, like a low object standing there (0.8-0.9 m at 20-40
// m on the `raven` drives), and is a phantom. But a standing object's rows
// are all at one range, while the road recedes row by row: on a flat road
// the disparity at a row is b * (row - horizon) / camera height (baseline
// b), so a window's lower half matches at a larger disparity than its upper
// half, by b * (h / 2) / camera height pixels for a window h rows tall.
//
// The same test drops a window across a depth edge whose lower half lies
// on something nearer than its upper half (a low object's foot under far
// background): that window is not one object at one range either. Keeping
// only windows wholly below the horizon (where a road patch must lie) cut
// the test's cost from 11 % of the 160x120 pipeline's time to 1 %, but kept
// most of the phantoms (1.10 per frame against 0.99 on the drives below):
// most of what it drops straddles a depth edge.
//
// How: the window's upper and lower halves are each corresponded (3.6,
// the pipeline's correspondence options) within +-search_px of the window's
// disparity; the window is a road patch when both are accepted and the
// lower half's disparity exceeds the upper's by more than `fraction` of the
// flat road's step.
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "raven/match/feature_group_correspondence.h"

namespace raven {

struct RoadPatchOptions {
  // Share of the flat road's disparity step between the halves above which
  // the window is a road patch; 0: the test is off. Measured on the `raven`
  // drives (seeds 1-3; phantoms per frame, confidence of detection): off
  // 1.14, 0.932; 0.5 from 6 px 0.99, 0.932 (every target the same); 0.6:
  // 1.02; 0.4: 0.96, 0.928; 0.3: 0.93, 0.917. hd drive: 5.98 -> 5.67, the
  // targets the same.
  double fraction = 0.5;
  // Windows shorter than this are not tested: their halves' step is under
  // a pixel, within the halves' own disparity noise (from 4 px: phantoms
  // 0.96, confidence 0.920; from 8 px: 1.12).
  int min_height_px = 6;
  // Disparities searched for each half around the window's, pixels.
  int search_px = 3;
  std::string Check() const;
};

// True when `window` (right-image pixels, inside the image) ranged at
// disparity_px is a patch of road. left/right/correspondence/
// left_from_aligned: as for the CorrespondWindows pass that ranged the
// window, whose workspace (and its colour balance) this reuses; a fresh
// workspace matches with unit gains. baseline_m and camera_height_m: the
// rig's; an unknown or non-positive camera height, or options.fraction ==
// 0, turns the test off (false).
bool IsRoadPatch(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window, double disparity_px,
                 double baseline_m, std::optional<double> camera_height_m, const RoadPatchOptions& options,
                 const CorrespondenceOptions& correspondence, CorrespondenceWorkspace& workspace,
                 const cv::Matx23d* left_from_aligned = nullptr);

}  // namespace raven
