// Feature group correspondence (thesis 3.6, 4.4): each histogram window of
// the right image is turned into a horizontal colour band (its rows
// averaged) and colour cross optimised against the left image's band over
// the same rows, from the window's left edge to the image's right edge (the
// perspective constraint: the match lies to the right). Windows whose best
// total error is too high are dropped.
//
// Beyond the thesis: subpixel refinement of the minimum (ColourCrossOptions
// ::subpixel), a uniqueness test (best against the best rival minimum) so
// that periodic structure does not pass, and an optional colour balance
// between the cameras, whose unmatched CCD colour characteristics the thesis
// names as a cause of failed correspondences (4.4.1).
#pragma once

#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/band/colour_band.h"

namespace raven {

struct CorrespondenceOptions {
  // Largest accepted mean colour distance (eq. 3-1, 8-bit units) at the best
  // shift. Matched bands of one object differ by sensor noise, residual
  // vertical misalignment and perspective. Measured on the `raven` drive
  // (1.5 px vertical shift, 0.4 deg roll left uncorrected, noise 3 levels):
  // 18 rejected most correct SUV matches (confidence 0.33), 40 kept them
  // (0.52) with few extra phantoms (1.6 per frame against 1.1).
  double max_error = 40.0;
  // Largest accepted ratio best error / best rival error (0 = unique, 1 =
  // ambiguous). Periodic structure (a fence, windows of a facade) has rivals
  // nearly as good as the best.
  double max_uniqueness_ratio = 0.85;
  // Disparity search range, pixels. max_disparity_px < 0 searches to the
  // image's right edge, as the thesis does; a bound from the nearest range of
  // interest (z_min = f s / d_max) cuts the work.
  int min_disparity_px = 0;
  int max_disparity_px = -1;
  SubpixelFit subpixel = SubpixelFit::kInterpolated;
  // Scale the left band's channels by the ratio of the two images' channel
  // means before matching (a global gain correction between the cameras).
  bool colour_balance = true;
  std::string Check() const;
};

enum class CorrespondenceStatus {
  kAccepted,
  kNoRoom,         // the window touches the right edge: no shift to try
  kErrorTooHigh,   // best total error above max_error (3.6)
  kAmbiguous,      // a rival minimum nearly as good (uniqueness test)
};
const char* CorrespondenceStatusName(CorrespondenceStatus status);

// The verdict on a match with this error and best/rival ratio: too high an
// error (3.6), else ambiguous (the uniqueness test), else accepted.
CorrespondenceStatus JudgeMatch(double error, double uniqueness_ratio, const CorrespondenceOptions& options);

struct WindowCorrespondence {
  CorrespondenceStatus status = CorrespondenceStatus::kNoRoom;
  double disparity_px = 0;     // subpixel shift: left column = right column + disparity
  int disparity_whole_px = 0;  // whole-pixel minimum, the thesis's result
  double error = 0;            // mean colour distance at the minimum
  double uniqueness_ratio = 0;
  double sharpness = 0;
  // The band's rival: its error curve's lowest other minimum (outside the
  // best one's valley), the one the uniqueness test compared with; none
  // when the curve has no other minimum.
  bool has_rival = false;
  int rival_disparity_px = 0;
  bool accepted() const { return status == CorrespondenceStatus::kAccepted; }
};

// Per-frame channel gains left -> right (multiply left values).
struct ColourBalance {
  float gain_b = 1, gain_g = 1, gain_r = 1;
};
// Ratio of channel means over both whole images (CV_8UC3 each).
ColourBalance EstimateColourBalance(const cv::Mat& left, const cv::Mat& right);

struct CorrespondenceWorkspace {
  ColourBand window_band, search_band;
  ColourCrossWorkspace cross;
  // The gains the last CorrespondWindows call used (EstimateColourBalance
  // of its images, or unity without colour_balance), for further
  // CorrespondWindow calls on the same pair.
  ColourBalance balance;
};

// Corresponds every window (right-image pixels, inside the image) against
// the left image. left and right: CV_8UC3, same size. `out` gets one entry
// per window, in order. Throws std::invalid_argument on bad images/options.
// left_from_aligned (optional): the registration correction applied the
// thesis's way (4.2), as a coordinate transform when the left band is read
// (HorizontalColourBandMapped); null reads `left` as it is.
void CorrespondWindows(const cv::Mat& left, const cv::Mat& right, std::span<const cv::Rect> windows,
                       const CorrespondenceOptions& options, std::vector<WindowCorrespondence>& out,
                       CorrespondenceWorkspace& workspace,
                       const cv::Matx23d* left_from_aligned = nullptr);

// One window; `balance` from EstimateColourBalance (or identity).
WindowCorrespondence CorrespondWindow(const cv::Mat& left, const cv::Mat& right,
                                      const cv::Rect& window, const CorrespondenceOptions& options,
                                      const ColourBalance& balance,
                                      CorrespondenceWorkspace& workspace,
                                      const cv::Matx23d* left_from_aligned = nullptr);

// One window within +-search_px of a disparity already found for it or for
// a window it is part of (the road-patch and depth-edge tests' halves):
// CorrespondWindow with the disparity range narrowed to [floor(d) - search,
// ceil(d) + search] (and to at least 0), with the colour balance of the
// CorrespondWindows pass that filled `workspace`.
WindowCorrespondence CorrespondNear(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                                    double disparity_px, int search_px,
                                    const CorrespondenceOptions& options,
                                    CorrespondenceWorkspace& workspace,
                                    const cv::Matx23d* left_from_aligned = nullptr);

}  // namespace raven
