// Sub-pixel window edges: beyond the thesis, the fitted window's four edges
// placed between pixels by the colour of the pixels they cross.
//
// Why: a fitted window (window_fit.h) is the colour region's bounding box in
// whole pixels, and its width and height at the window's range (3.7) are
// the object's size (4.5.1). At 160x120 a road sign at 20-40 m is 3-8 px
// tall, so the half pixel a box edge can miss on each side is 10-30 % of
// the size: most of the dimensional error left. The pixels along an edge
// tell where it lies: a pixel half covered by the object has a colour half
// way between the object's and the background's (the camera integrates
// over the pixel; so does the simulator's anti-aliasing).
//
// For each edge (top shown; the others alike) and each pixel column c of
// the window:
//   - object colour O: the pixel one row inside the box (c, y0 + 1), taken
//     as wholly object; background colour B: the pixel two rows outside
//     (c, y0 - 2), taken as wholly background;
//   - coverage of the box's own edge pixel (c, y0) and of the pixel just
//     outside (c, y0 - 1): the projection of its colour on the line from B
//     to O (eq. 3-1's colour space), clamped to [0, 1];
//   - the edge at that column lies a_out - (1 - a_in) pixels outward of the
//     box's whole-pixel edge (the object's extent is conserved: what the
//     inside pixel lacks and the outside pixel holds).
// Columns where O and B are nearer than min_contrast (no edge there, or the
// object does not reach this edge at that column: a disc's top) are
// skipped. The box's edge is where the object reaches farthest: the
// largest column shift (the mean of the `extreme` largest, when more),
// clamped to +-max_shift_px. An edge without enough columns (min_columns),
// too near the image's border, or on a box under min_side_px along the
// other axis, stays where it is.
//
// Pure function of the image and the box; no allocation.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace raven {

struct SubpixelEdgeOptions {
  bool enabled = true;
  // Smallest colour distance (eq. 3-1, 8-bit units) between a column's
  // object and background colours for its coverage to count. The sensor
  // noise (3 levels per channel) is a coverage error of noise / contrast.
  double min_contrast = 40.0;
  // Columns (rows, for the side edges) needed, and how many of the largest
  // shifts are averaged.
  //
  // Measured on the `raven` drives (seeds 1-3 at 160x120 with each seed's
  // calibrated rig, pooled over normalized distance 5-40; median |w| / |h|
  // errors of the detected targets; signed medians): off 10.6 / 14.8 %
  // (-5.8 / -9.8 %: whole-pixel boxes miss the rims); extreme 1 (default)
  // 10.2 / 10.7 % (-0.7 / -6.2 %); 2: 10.8 / 11.4 %; 3: 12.6 / 11.8 %.
  // min_contrast 30: 10.6 / 10.4 %; 50: 10.8 / 11.3 %. Inward moves
  // limited to half a pixel: 10.1 / 10.9 %; none: 10.0 / 11.0 %. The edge
  // pixel's coverage by its colour distance from the background instead of
  // the projection: 10.8 / 10.6 %. Per target, off -> on: stop 9.2 / 8.3 ->
  // 3.7 / 4.6 %, the SUV 6.7 / 11.8 -> 5.6 / 7.7 %. What is left is mostly
  // the two diamonds (crosswalk, merge-left: 10-22 % too small), whose
  // fits hold only their bright upper part against dark trees, not a rim.
  // Confidence, phantoms and z errors unchanged.
  int min_columns = 1;
  int extreme = 1;
  // An edge moves at most this far either way (1.5: the same figures).
  double max_shift_px = 1.0;
  // Smallest box side, pixels, for its edges to be refined (the object
  // colour one pixel inside must be the object's own).
  int min_side_px = 3;
  std::string Check() const;
};

struct SubpixelEdges {
  cv::Rect2d box;     // the window with its edges moved (the input when none was)
  int edges_moved = 0;  // how many of the four edges were refined
};

// image: CV_8UC3 (the image the window was fitted on); window: inside the
// image. Throws std::invalid_argument otherwise.
SubpixelEdges RefineWindowEdges(const cv::Mat& image, const cv::Rect& window,
                                const SubpixelEdgeOptions& options);

}  // namespace raven
