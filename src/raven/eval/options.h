// What `raven eval` judges and how strictly: the tolerances of the thesis's
// detection and measurement results (Formwalt 2000, sections 4.4 and 4.5).
//
// The tolerances and why they are what they are:
//
// * Targets. The thesis scores the objects it drove up to (two stop signs, an
//   SUV); trees, poles and buildings are the clutter histogram zooming also
//   selects (Figure 4.4) and are never targets. So every truth label except
//   the clutter labels is a target by default. Every truth object, clutter
//   included, can absorb a detection: a window on a tree found a real object,
//   it is not a phantom.
//
// * "On" an object. A detection window is on a truth object when at least
//   `containment` (50 %) of the window's area lies inside the truth box grown
//   by `box_margin_px` (1 px) on every side. Containment, not IoU, because a
//   close target is broken into several blocks (Figure 4.5) and each block
//   has a small IoU with the whole target although it lies entirely on it.
//   The 1 px margin allows for anti-aliased and blurred edges, which matter at
//   the thesis's 160x120 where a stop sign at 50 m is about 3 px wide. A
//   window several times larger than a target holds it but is not on it (the
//   share of the window on the target is small). A window on several objects
//   goes to the one holding the largest share of it; on a tie (a sign in
//   front of a building holds all of a window that the building holds too)
//   to the nearer object, the one that is visible there.
//
// * Correctly corresponded. The thesis calls a one-pixel disparity error a
//   proper correspondence (Figure 4.6), so the default tolerance is
//   |disparity_det - disparity_true| <= 1 px. With Correspondence::kRange the
//   detection's depth is turned into the disparity it implies,
//   d_eq = disparity_true * z_true / z_det, for pipelines whose disparity_px
//   is in rectified pixels that do not compare with the truth's. Depth z, not
//   the straight-line distance, because disparity is inversely proportional
//   to z (eq. 3-15: z = s / (tan a2 - tan a1); exactly so for rectified
//   pinhole images, to first order for the view-angle model of eq. 3-7).
//
// * Confidence (4.4). The fraction of the frames in the symmetric window
//   [f - window_half_width, f + window_half_width] (the thesis's eleven-point
//   interval: five frames either side) in which the target is present in the
//   truth AND detected: selected (some window on it) and corresponded (some
//   window on it within the disparity tolerance). Blocking counts as
//   detection when a block is corresponded properly, as the thesis says.
#pragma once

#include <string>
#include <vector>

namespace raven::eval {

// How a detection's correspondence is judged against the truth.
enum class Correspondence {
  kDisparity,  // |disparity_px(det) - disparity_px(truth)| <= tolerance
  kRange,      // the same test on d_eq = disparity_true * z_true / z_det
};

// "disparity" / "range"; ParseCorrespondence throws std::invalid_argument on
// anything else.
const char* CorrespondenceName(Correspondence c);
Correspondence ParseCorrespondence(const std::string& name);

struct EvalOptions {
  // Labels that are targets. Empty: every label not in clutter_labels.
  std::vector<std::string> target_labels;
  // Labels that are never targets when target_labels is empty: the
  // background objects histogram zooming also selects (Figure 4.4).
  std::vector<std::string> clutter_labels = {"pole", "building", "tree"};
  // Half-width of the confidence window in frames: 5 gives the thesis's
  // eleven-point interval (4.4). Frames are truth frame numbers.
  int window_half_width = 5;
  // Largest |disparity error| in pixels that is still a proper
  // correspondence: the thesis's "one pixel error" of Figure 4.6.
  double disparity_tolerance_px = 1.0;
  // Least share (0, 1] of a detection's box area inside the grown truth box
  // for the detection to be on that object. 0.5: most of the window is on it,
  // so a block of the target counts (Figure 4.5) and a window much larger
  // than the target does not.
  double containment = 0.5;
  // Pixels the truth box is grown by on every side before the containment
  // test: blurred edges at 160x120, where a far target is 3 px wide.
  double box_margin_px = 1.0;
  // How correspondence is judged (see the header comment).
  Correspondence correspondence = Correspondence::kDisparity;

  // True when label is a target under these options.
  bool IsTarget(const std::string& label) const;

  // Empty when usable; otherwise a message naming the bad field
  // ("containment: must be in (0, 1], got 1.5").
  std::string Check() const;
};

}  // namespace raven::eval
