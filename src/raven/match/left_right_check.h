// The left-right consistency check (beyond the thesis): a window's match,
// corresponded back from the left image into the right one, must land
// where the window is.
//
// Why: beside an object's right side the left camera does not see the
// background that the right camera sees there (the object, shifted further
// right in the left image, hides it). A window on that background finds
// its colours in the left image only past the object, at a larger shift
// than its own: it is reported nearer than it is, at about the object's
// range, and beside the object it is a phantom (on the `raven` drives:
// bin-sized windows right of the SUV at whole-pixel disparities). Matched
// back, the left window there finds its own colours in the right image at
// the background's smaller shift, not the window's.
//
// How: the left-image window at the window's disparity (rounded to a whole
// column; its rows the same, as correspondence's) gives a horizontal colour
// band, which is colour cross optimised against the right image's band
// within +-search_px of the disparity, towards the left (the perspective
// constraint the other way round); the colour balance is applied to the
// left band. The window is inconsistent when the back-match is accepted by
// the correspondence options and lands more than tolerance_px from the
// window's disparity, towards a smaller one: the left window shows
// something farther than the window was found, the signature of an
// occluded background. A back-match that is not accepted (no texture,
// ambiguous, too high an error) says nothing, and neither does one at a
// larger disparity (not what occlusion does).
//
// Measured on the `raven` drives (seeds 1-3, the calibrated rig, after the
// depth-edge test): phantoms 0.49 -> 0.41 per frame, every target's
// confidence unchanged; rejecting back-matches off either way (the usual
// symmetric check) 0.41 too, but the confidence 0.934 -> 0.928 (crosswalk
// 0.86 -> 0.83: a small sign's left window holds more of what is beside
// it). The hd drive: 4.48 -> 4.25, the targets unchanged.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "raven/match/feature_group_correspondence.h"

namespace raven {

struct LeftRightCheckOptions {
  bool enabled = true;
  // Largest difference between the back-match's disparity and the
  // window's, pixels: the thesis's proper correspondence (Figure 4.6).
  double tolerance_px = 1.0;
  // Disparities searched for the back-match around the window's, pixels.
  int search_px = 3;
  std::string Check() const;
};

// The back-match of `window` (right-image pixels, inside the image) at
// disparity_px: its disparity and status. left/right/correspondence/
// left_from_aligned: as for the CorrespondWindows pass that corresponded
// the window, whose workspace (and its colour balance) this reuses. A left
// window that leaves the image is kNoRoom.
WindowCorrespondence CorrespondBack(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                                    double disparity_px, int search_px,
                                    const CorrespondenceOptions& correspondence,
                                    CorrespondenceWorkspace& workspace,
                                    const cv::Matx23d* left_from_aligned = nullptr);

// False when the back-match is accepted and lands more than tolerance_px
// below disparity_px (see above); true otherwise, and when the check is
// off. Throws std::invalid_argument on bad options.
bool IsLeftRightConsistent(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                           double disparity_px, const LeftRightCheckOptions& options,
                           const CorrespondenceOptions& correspondence, CorrespondenceWorkspace& workspace,
                           const cv::Matx23d* left_from_aligned = nullptr);

}  // namespace raven
