// Per-frame matching of detection windows to truth objects, and the
// correspondence test of thesis 4.4. Pure functions; see options.h for the
// tolerances and why.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "raven/eval/options.h"
#include "raven/io/records.h"

namespace raven::eval {

// Share in [0, 1] of the detection box's area that lies inside the truth box
// grown by margin_px on every side. Boxes are [x, y, w, h] right-image pixels
// covering [x, x + w) x [y, y + h). A zero-area detection (w or h is 0, a line
// or a point) counts as 1 when its centre lies inside the grown box (edges
// included) and 0 otherwise, so that it neither divides by zero nor escapes
// being matched.
double ContainedFraction(const BoxPx& detection, const BoxPx& truth, double margin_px);

// Area in square pixels of the intersection of two boxes (no margin).
double OverlapArea(const BoxPx& a, const BoxPx& b);

// For each detection, the index into `objects` of the truth object it is on,
// or -1 when it is on none (a phantom). A detection is on an object when
// ContainedFraction(det, object, options.box_margin_px) >= options.containment;
// when it is on several it goes to the one with the largest share, ties
// (within 1e-9) to the object with the smallest straight-line distance
// |position_m|, then to the first listed.
std::vector<int> AssignDetections(const std::vector<Detection>& detections,
                                  const std::vector<TruthObject>& objects,
                                  const EvalOptions& options);

// The disparity the detection is judged by: its disparity_px for
// Correspondence::kDisparity; truth.disparity_px * z_true / z_det for
// kRange. Empty when kRange cannot be applied (the detection's or the
// truth's depth is not > 0).
std::optional<double> JudgedDisparityPx(const Detection& detection, const TruthObject& truth,
                                        const EvalOptions& options);

// True when the detection's disparity agrees with the truth within
// options.disparity_tolerance_px (a proper correspondence, Figure 4.6).
bool IsCorrectlyCorresponded(const Detection& detection, const TruthObject& truth,
                             const EvalOptions& options);

// The measurement errors of thesis 4.5, in the order of ErrorKind.
enum ErrorKind : int {
  kErrorX = 0,    // ex = (x_det - x_true) / D,  D = |position_true|
  kErrorY,        // ey = (y_det - y_true) / D
  kErrorZ,        // ez = (z_det - z_true) / D
  kErrorRange,    // er = (|position_det| - D) / D
  kErrorWidth,    // ew = (w_det - w_true) / w_true
  kErrorHeight,   // eh = (h_det - h_true) / h_true
  kNumErrorKinds
};
using RelativeErrors = std::array<std::optional<double>, kNumErrorKinds>;

// "x", "y", "z", "range", "width", "height".
const char* ErrorKindName(int kind);
// "ex", "ey", "ez", "er", "ew", "eh": the keys of metrics.json's series.
const char* ErrorKindKey(int kind);

// Relative errors of a detection against its truth object (thesis 4.5:
// positions relative to the straight-line distance, sizes relative to the
// true size). An entry is empty when it is undefined: D = 0 for the
// positional ones, a true width or height of 0 for the dimensional ones.
RelativeErrors ComputeRelativeErrors(const Detection& detection, const TruthObject& truth);

}  // namespace raven::eval
