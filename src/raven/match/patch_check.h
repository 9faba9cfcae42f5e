// The patch check (beyond the thesis): a window's match must also be the
// better one in two dimensions.
//
// Why: feature group correspondence (3.6) compares horizontal colour bands,
// each column of the window averaged over its rows. The band keeps the
// colours' order along the row and drops their arrangement down it, so a
// window can find its band in the left image at a disparity where the
// pixels themselves do not match: a pole 1-3 px away matched 5-35 px too
// near, a far tree crown matched at 21-39 px against a patch of facade and
// foliage that happens to average to the same columns. On the `raven`
// drives a quarter of the detections lie on an object but more than 1 px off
// its disparity; the ones on nothing are phantoms.
//
// How: the mean colour distance (eq. 3-1) between the window's pixels and
// the left image's at the match's disparity (linear along the row, the
// correspondence's colour balance applied, read through the registration's
// coordinate transform when it is applied that way) against the same at the
// band's rival minimum (the lowest other minimum of its error curve, the one
// the uniqueness test compared with). The window fails unless its own is
// at most max_ratio x the rival's: a uniqueness test in two dimensions. No
// rival (a band with one minimum) passes. Two patch comparisons per window,
// nothing like matching the patch at every disparity.
//
// Measured (seeds 1-3, each seed's calibrated rig, raven run + raven eval
// over normalized distance 5-40): detections on an object more than 1 px
// off its disparity 16.7 -> 12.3 a frame, those within 1 px 47.2 -> 46.8;
// phantoms 0.17 -> 0.15 a frame (bogus near matches); every target's
// confidence and error the same. Seeds 4 and 5: the same targets, phantoms
// 0.22 and 0.38 unchanged. The nominal rig: phantoms 0.19 -> 0.17. The hd
// drive: phantoms 1.03 -> 0.95, the targets' confidences and x, y, z errors
// the same.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "raven/match/feature_group_correspondence.h"

namespace raven {

struct PatchCheckOptions {
  bool enabled = true;
  // The window fails when its patch distance exceeds max_ratio x the
  // rival's. Seeds 1-3 (phantoms a frame / detections more than 1 px off an
  // object's disparity a frame): 1.0 0.16 / 13.9; 0.9 0.16 / 12.9; 0.85 0.15 /
  // 12.3; 0.8 0.14 / 11.6; 0.7 0.14 / 10.3 but the mean of the targets'
  // confidences 0.969 -> 0.966. On seeds 4 and 5, which chose nothing
  // before, 0.8 costs seed 4's yield 0.97 -> 0.93 and 0.85 nothing: 0.85
  // (five seeds pooled: phantoms 0.22 -> 0.21, every target the same).
  double max_ratio = 0.85;
  std::string Check() const;
};

// Mean colour distance (eq. 3-1) between `window` of the right image and the
// left image's pixels at column + disparity_px on the same rows, the left
// values linearly interpolated along the row (bilinearly through
// left_from_aligned when given, see HorizontalColourBandMapped) and scaled
// by `balance`; columns past the left image's right edge read its last
// column. A window larger than 64 px a side is sampled on a grid of at most
// 64 x 64 of its pixels (at hd: the same phantoms as every pixel, 0.95 a
// frame, where a 32 x 32 grid gives 0.97; the full windows cost 9 % of the
// hd frame). left, right: CV_8UC3 of one size; window inside
// them.
double PatchColourDistance(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                           double disparity_px, const ColourBalance& balance,
                           const cv::Matx23d* left_from_aligned = nullptr);

// False when `match` (the window's correspondence at disparity_px) has a
// rival whose patch distance is lower than the window's own by more than
// options.max_ratio allows; true otherwise, and when the check is off.
// left/right/left_from_aligned and workspace (its colour balance): as for
// the CorrespondWindows pass that found the match. Throws
// std::invalid_argument on bad options.
bool PatchAgrees(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window, double disparity_px,
                 const WindowCorrespondence& match, const PatchCheckOptions& options,
                 const CorrespondenceWorkspace& workspace,
                 const cv::Matx23d* left_from_aligned = nullptr);

}  // namespace raven
