// Single-point contrast extraction of a cross-hair target (thesis 4.5: "these
// 60 test images were reduced to single point contrast images"): find the
// one dark cross on a light card in an image and measure its centre to a
// fraction of a pixel.
//
// Method. (1) Darkness D = closing(gray) - gray: a grey-level morphological
// closing fills every dark structure thinner than its kernel, so D is the
// contrast of thin dark lines against their local background and is zero on
// broad dark regions. (2) Cross response: at each pixel the smallest of the
// four arm means of D (left, right, up, down, offsets 1..arm_px). Only a
// crossing of two dark lines has all four arms dark; a single bar, the
// card's stand or an edge has at most two. (3) The peak of the response in
// the search window is the coarse centre. (4) Subpixel: each bar's centre
// line is measured row by row (vertical bar) and column by column
// (horizontal bar) as the half-area point (median) of the darkness of the
// grey profile across it, away from the crossing, and a straight line
// fitted to each; the centre is
// the lines' intersection. Lines, not a 2-D centroid, so that the card's
// stand below the cross, a tilt of the cross (camera roll) and unequal arm
// lengths cannot bias it.
//
// Pixel convention: (column, row) of pixel centres, zero-based (OpenCV).
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace raven::calibration {

struct CrosshairExtractionOptions {
  // Half-length of the four arms probed by the cross response, pixels; 0 =
  // max(3, width / 40): 4 px at 160 px, the half-extent of the thesis-sized
  // cross (0.2 m) seen at ~3.5 m by a 55 degree camera.
  int arm_px = 0;
  // Side of the closing kernel that estimates the local background, pixels
  // (odd); 0 = max(7, width / 16) rounded up to odd: 11 at 160 px, wider
  // than any bar of the cross at the thesis's 1.5 m nearest range.
  int background_px = 0;
  // Smallest accepted cross response (darkness of the weakest arm),
  // 8-bit grey levels. 25 is ~8 sigma of the thesis cameras' noise and a
  // tenth of black-on-white contrast.
  double min_contrast = 25.0;
  // Half-width of the grey profiles measured across each bar, pixels; 0 =
  // arm_px. It must hold the bar and some card on both sides.
  int profile_half_width_px = 0;
  // Where to look, in the image's pixels; empty = the whole image. The
  // cross-hair calibration sets it around the nominal projection of the
  // surveyed target position, so clutter elsewhere cannot be mistaken for it.
  std::optional<cv::Rect> search_window;

  // Empty when usable, else a message naming the bad field.
  std::string Check() const;
};

enum class CrosshairStatus {
  kFound,
  kNoContrast,   // no cross response above min_contrast in the search window
  kLineFitFailed,  // a bar had no usable profile (the cross is cut by the image edge)
};

const char* ToString(CrosshairStatus status);

struct CrosshairExtraction {
  CrosshairStatus status = CrosshairStatus::kNoContrast;
  cv::Point2d centre_px;     // subpixel centre, valid when status == kFound
  cv::Point coarse_px;       // the response peak (integer pixel)
  double contrast = 0.0;     // cross response at the peak, grey levels
  double vertical_slope = 0.0;    // d column / d row of the vertical bar's line
  double horizontal_slope = 0.0;  // d row / d column of the horizontal bar's line
  double line_rms_px = 0.0;  // RMS residual of the profile centres about both lines
  int profiles_used = 0;     // bar profiles that entered the two line fits
};

// image: CV_8UC3 (BGR, averaged over the planes) or CV_8UC1. Throws
// std::invalid_argument on another type, an empty image, or bad options.
CrosshairExtraction ExtractCrosshair(const cv::Mat& image,
                                     const CrosshairExtractionOptions& options = {});

}  // namespace raven::calibration
