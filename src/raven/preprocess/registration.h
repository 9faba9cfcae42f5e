// Registration preprocessing (thesis 3.4, Figure 3.4; results 4.2).
//
// Cheap cameras on a vibrating vehicle drift out of row alignment. The
// thesis corrects the vertical shift and the roll between the two images in
// software, before anything else: both images are cut into three equal
// vertical strips, each strip becomes a vertical colour band (rows averaged
// across the strip), each right band is colour cross optimised against the
// left one over +-1/5 of the image height (the a-priori knowledge that the
// cameras are nearly aligned: receiver noise cannot cause a massive
// accidental correction, and the search is five times shorter), and the
// least-squares line through the three strip shifts gives an intercept (the
// vertical shift) and an angle (the roll).
//
// Sign convention (CONTRACT "Registration"): the left-image row that
// matches right-image row r at column c is
//     r + shift_px + tan(roll_deg) * (c - (W-1)/2).
//
// Beyond the thesis (issue 4):
//  - subpixel strip shifts (SubpixelFit of the shared colour-band primitive);
//  - the roll's blur removed: each strip's band is the mean of narrower
//    sub-strip bands, and after the first line fit the left sub-bands are
//    re-read along the fitted slope before the strips are matched again
//    (at 3 degrees the rows of a 53 px strip drift by 2.8 px across it);
//  - a confidence for every estimate (texture of the bands, depth and
//    uniqueness of each minimum, agreement of the three strips with one
//    line), so that a textureless pair (sky, a uniform wall) says so
//    instead of returning a wrong value;
//  - a Registrar that holds the last good correction through frames of low
//    confidence and smooths the estimate over the frames of a video;
//  - the rotation about the vertical axis (yaw), which the thesis says its
//    preprocessor cannot see and which biases range the most, estimated
//    from the far background as a disparity offset (infinity_disparity.h).
#pragma once

#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/band/colour_band.h"
#include "raven/preprocess/point_refinement.h"

namespace raven {

struct RegistrationOptions {
  // Equal-width vertical strips (thesis: three; the least-squares line then
  // has one degree of freedom left to check the strips' agreement). >= 2.
  int strips = 3;
  // Sub-strips per strip whose bands are kept apart so that the left band
  // can be re-read along the fitted roll (see refine_passes). 1 disables
  // de-rolling. 8 keeps each sub-strip's slant under 0.35 px at 3 degrees
  // and 160 px wide; more costs little. Without refine passes they are the
  // taper's steps only, and each strip's band is read in one pass with
  // their weights per column (WeightedVerticalColourBand: 65.7 against
  // 85.9 us a 160x120 pair on the 126 sweep pairs, the same roll error).
  int sub_strips = 8;
  // Weight the sub-strips of each strip by a Hann taper (see TaperAt).
  bool taper = true;
  // Search range as a fraction of the image height, each side (thesis:
  // one-fifth). Shifts beyond it are not found: the a-priori bound.
  double search_fraction = 0.2;
  // Subpixel strip shifts. The point refinement below does the precise
  // work, so the bands only need to start it within a pixel: the cheap
  // equiangular fit did as well there as golden-section interpolation
  // followed by least squares (same error over the 25-pair sweep) at a
  // tenth of the time.
  SubpixelFit subpixel = SubpixelFit::kEquiangular;
  // Then refine each strip's shift by least squares on cubic-interpolated
  // bands (no pull towards whole pixels; see RefineShiftLeastSquares). For
  // band-only estimates (point_refinement off).
  bool least_squares_subpixel = false;
  // Passes after the first that re-read the left bands along the current
  // roll and re-match each strip within +-refine_radius_px of its shift.
  // Useful for band-only estimates; with point refinement it changed
  // nothing measurable (25-pair sweep), so 0.
  int refine_passes = 0;
  int refine_radius_px = 3;
  // Confidence terms (see RegistrationEstimate::confidence):
  // band texture (standard deviation of the right band along its rows,
  // 8-bit levels) below texture_min_levels counts as none, above
  // texture_good_levels as full.
  double texture_min_levels = 1.0;
  double texture_good_levels = 4.0;
  // Depth of the error valley: (median error - min error) / median error
  // at which the valley counts as fully sharp.
  double valley_good_depth = 0.3;
  // Uniqueness ratio (min error / rival minimum) at or above which a strip
  // is ambiguous (confidence 0); below uniqueness_good fully unique.
  double uniqueness_max = 0.9;
  double uniqueness_good = 0.5;
  // Disagreement of the strips with one line (rms residual of the fit,
  // pixels) at which the agreement factor falls to exp(-1).
  double agreement_scale_px = 0.5;
  // Strips with a confidence below this are left out of the line fit.
  double min_strip_confidence = 0.05;
  // Refine the band estimate with points matched in two dimensions
  // (point_refinement.h): the bands' answer is biased by the disparity.
  bool point_refinement = true;
  PointRefinementOptions points;
  // Refinements, each from the last one's estimate (a later round searches
  // each point near its disparity, on the row the last fit predicts).
  // Measured on 124 sweep pairs (7 shifts x 6 rolls x 3 frames): one round
  // gives roll error rms 0.043 deg, 93 pairs within 0.05; two 0.045, 91.
  // A second round's start is the first fit, and a point whose match is
  // poorly conditioned vertically stays near it.
  int point_rounds = 1;
  // TrackRegistration: rows searched each side of a point's predicted row.
  int tracking_search_px = 0;
  // Robust scatter of the points about the fitted line (pixels) at which
  // their agreement factor falls to exp(-1); on the raven drives the
  // scatter is 0.15-0.25 px.
  double point_scatter_px = 0.4;
  // Beyond the thesis (4.2: "preprocessing does not account for rotational
  // errors about the y-axis - the most critical source of errors for
  // ranging"): a rotation about the vertical axis adds about f tan(yaw) to
  // every disparity, so features at infinity show it directly. When on, the
  // refined points' horizontal disparities give it as their
  // infinity_quantile quantile: the far background is the low end of the
  // disparity distribution (sky has no points; the road ahead and the
  // distant scenery do).
  bool estimate_infinity_disparity = false;
  double infinity_quantile = 0.05;
  std::string Check() const;
};

// One strip's measurement.
struct StripShift {
  int x0 = 0, x1 = 0;         // columns [x0, x1) of the strip
  double centre_column = 0;   // (x0 + x1 - 1) / 2
  double shift_px = 0;        // left row = right row + shift at this column
  double error = 0;           // mean colour distance at the minimum (eq. 3-1)
  double texture_levels = 0;  // standard deviation of the right band
  double valley_depth = 0;    // (median - min) / median of the error curve
  double uniqueness_ratio = 0;
  double confidence = 0;      // in [0, 1]
  bool used = false;          // entered the line fit
};

struct RegistrationEstimate {
  double shift_px = 0;     // intercept at the centre column (W-1)/2, pixels
  double roll_deg = 0;     // atan of the fitted slope, degrees
  // In [0, 1]; 0 = no usable estimate, and then shift_px = roll_deg = 0.
  // The product of the structure the pair has (the weakest used strip's
  // texture, depth and uniqueness of its minimum) and the agreement of the
  // measurements with one shift and roll (the points': enough of them, most
  // on the line, little scatter; or the strips' residual about their line,
  // halved when only two strips could be used or the point refinement
  // failed).
  double confidence = 0;
  double residual_px = 0;  // rms distance of the used strips from the line
  int strips_used = 0;
  std::vector<StripShift> strips;
  // The point refinement: whether it replaced the band estimate, and its
  // statistics.
  bool refined = false;
  PointRefinementResult point_fit;
  // The disparity of the far background (estimate_infinity_disparity): the
  // offset a rotation about the vertical axis adds to every disparity,
  // left column - right column, pixels. Valid only when refined.
  bool infinity_valid = false;
  double infinity_disparity_px = 0;
  // TrackRegistration's: refined from a known correction, without bands.
  bool tracked = false;
  bool valid() const { return confidence > 0; }
};

// Scratch space so that a per-frame call allocates nothing once warm.
struct RegistrationWorkspace {
  std::vector<ColourBand> left_sub, right_sub;  // per strip x sub-strip
  std::vector<int> sub_x0;                      // first column of each sub-strip
  std::vector<uint8_t> column_weights;          // one strip's taper per column
  ColourBand left_band, right_band;
  ColourCrossWorkspace cross;
  std::vector<double> sorted;
  std::vector<StripShift> strips;
  PointRefinementWorkspace points;
  std::vector<double> disparities;
};

// Estimates the vertical shift and roll of `left` relative to `right`
// (both CV_8UC3, same size, at least 8x8). Throws std::invalid_argument on
// bad images or options.
RegistrationEstimate EstimateRegistration(const cv::Mat& left, const cv::Mat& right,
                                          const RegistrationOptions& options,
                                          RegistrationWorkspace& workspace);
// The same into `estimate`, whose buffers are reused (allocation-free once
// warm, as the Registrar runs it).
void EstimateRegistration(const cv::Mat& left, const cv::Mat& right,
                          const RegistrationOptions& options, RegistrationWorkspace& workspace,
                          RegistrationEstimate& estimate);
// Convenience overload with its own workspace.
RegistrationEstimate EstimateRegistration(const cv::Mat& left, const cv::Mat& right,
                                          const RegistrationOptions& options = {});

// Tracking a video (beyond the thesis): a rig's misalignment drifts over
// minutes, so the last good correction (shift_px, roll_deg) predicts each
// point's row to a few hundredths of a pixel. Refines it from the points
// alone, without the bands, each point searched within
// options.tracking_search_px rows of its predicted one. The confidence is
// the points' agreement; 0 (and no correction) when they give no valid fit,
// and then EstimateRegistration is the answer. `estimate`'s buffers are
// reused.
void TrackRegistration(const cv::Mat& left, const cv::Mat& right, double shift_px,
                       double roll_deg, const RegistrationOptions& options,
                       RegistrationWorkspace& workspace, RegistrationEstimate& estimate);

// The correction as a mapping from a pixel of the right image's row frame
// to the left image: a rotation by roll about the image centre and the
// vertical shift, the way a rolled, shifted sensor images the scene
// (matching CONTRACT's relation to first order in the roll). 2x3, for
// cv::warpAffine with WARP_INVERSE_MAP and for coordinate transforms.
// disparity_offset_px (estimate_infinity_disparity) moves the left image's
// columns too, so that the aligned images' disparities are the rotation-free
// ones: aligned column x reads left column x + offset.
cv::Matx23d LeftFromAligned(double shift_px, double roll_deg, cv::Size size,
                            double disparity_offset_px = 0.0);

// The thesis's way of applying it (4.2), transforming coordinates when the
// image is read, is HorizontalColourBandMapped (raven/band/colour_band.h),
// which feature group correspondence uses.

// The alternative: warp the left image once into the right's row frame
// (bilinear, border replicated). `aligned` is reallocated only when its
// size or type changes. Colour images take an AVX2 path (taps gathered, 8
// pixels at a time) when the CPU has it; use_avx2 = false runs the scalar
// loop, which gives the same bytes.
void WarpLeftToAligned(const cv::Mat& left, const cv::Matx23d& left_from_aligned,
                       cv::Mat& aligned, bool use_avx2 = true);

// --- Over the frames of a video ------------------------------------------

struct RegistrarOptions {
  RegistrationOptions estimate;
  // Estimates below this confidence are not applied: the correction holds
  // its last good value (initially none: shift 0, roll 0).
  double min_confidence = 0.3;
  // Smoothing of good estimates over frames. A rig's misalignment is nearly
  // constant over a drive against the per-frame scatter of the estimate, so
  // the applied correction is the confidence-weighted mean of the good
  // estimates since the last reset: each new one moves it by confidence /
  // (the sum of the confidences so far) of the way, but never by less than
  // smoothing_floor * confidence, so that a slow drift is still followed
  // (0.1: over about ten frames). 1: each estimate moves it by its own
  // confidence of the way (next to no smoothing). Measured over 8 misaligned
  // rigs x 20 frames of the raven drive (the correction from the seventh
  // frame on, 112 frames): roll error rms 0.028 deg, 98 frames within 0.05,
  // the worst 0.062; the exponential smoothing used before (half the way
  // times the confidence) gave 0.032, 93 and 0.086; a floor of 0.05 0.028,
  // 98, 0.062; 0.2 0.029, 95, 0.068; 1 0.038, 86, 0.110.
  double smoothing_floor = 0.1;
  // A good estimate further than this from the applied correction (pixels
  // at the image's outer columns) resets the smoothing: the rig was knocked.
  double reset_jump_px = 3.0;
  // Estimate on one frame in this many and hold the correction in between
  // (once a good estimate exists; until then every frame is tried). A
  // rig's misalignment drifts over minutes, not frames: 10 at 30 fps
  // re-estimates three times a second at a tenth of the cost.
  int estimate_every = 1;
  // Once a good estimate exists, each estimate tracks it
  // (TrackRegistration: no bands, each point on its predicted row), and
  // the full estimate runs only when tracking gives less than
  // min_confidence (a knocked rig, a textureless view).
  bool track = true;
  std::string Check() const;
};

struct RegistrationState {
  RegistrationEstimate frame;     // this frame's own estimate
  double shift_px = 0;            // the correction applied to this frame
  double roll_deg = 0;
  double disparity_offset_px = 0; // estimate_infinity_disparity: the offset removed
  bool held = false;              // this frame's estimate was not trusted
  bool estimated = false;         // an estimate was made this frame (see estimate_every)
  bool have_good = false;         // some frame so far gave a good estimate
  int frames = 0;
};

// Stateful registration for a stream of pairs.
class Registrar {
 public:
  explicit Registrar(const RegistrarOptions& options = {});
  const RegistrationState& Update(const cv::Mat& left, const cv::Mat& right);
  const RegistrationState& state() const { return state_; }
  void Reset();

 private:
  RegistrarOptions options_;
  RegistrationWorkspace workspace_;
  RegistrationState state_;
  int since_estimate_ = 0;  // frames since the last estimate
  double confidence_sum_ = 0;  // of the good estimates averaged since the last reset
};

}  // namespace raven
