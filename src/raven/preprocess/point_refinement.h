// Point refinement of the registration estimate (beyond the thesis, 3.4).
//
// Why: a vertical colour band averages its strip's columns, and the two
// cameras see each strip's scene shifted horizontally by the disparity. A
// slanted edge (a road edge, a branch) that the disparity carries sideways
// reads as a vertical shift, and content crossing a strip's side changes its
// band. On the `raven` drives this leaves the band estimate at about 0.15 px
// and 0.2 degrees rms at 160x120, against the 0.25 px / 0.05 degrees
// (measured, tests/raven/preprocess). A point matched in two dimensions is
// immune: its horizontal disparity is searched, and only its vertical offset
// enters the fit.
//
// How: well-textured points of the right image's green channel (one per
// grid cell, the pixel whose weaker central-difference gradient is largest),
// each found in the left image near the row the band estimate predicts by a
// SAD search along the row over the disparity range, then located to
// subpixel precision in both directions by inverse-compositional
// Lucas-Kanade on a small patch (the template turned by the roll, so that
// the left patch is read on an unrotated grid with one set of bilinear
// weights: a vector per row); the vertical offsets then give
//     offset = shift + tan(roll) * (left column - (W-1)/2)
// by iteratively reweighted (Huber) least squares, the second-order term of
// the rotation, (1/cos(roll) - 1) * (row - (H-1)/2), removed first.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace raven {

struct PointRefinementOptions {
  // Grid of cells, one candidate point per cell, at any image size: the
  // estimate needs points spread over the width. Measured on 25 raven
  // pairs (shifts -10..10 px, rolls -3..3 deg): roll error rms 0.062 deg
  // with 12 x 8 cells, 0.044 with 16 x 12, 0.047 with 24 x 16.
  int grid_cols = 16;
  int grid_rows = 12;
  int patch_radius = 3;          // patch (2r+1)^2 pixels; 3: 7x7
  // A candidate's weaker gradient (central difference, 8-bit levels over two
  // pixels) must reach this: below it the patch cannot be located.
  int min_gradient = 12;
  // Disparity searched, pixels (left column - right column); the upper end
  // as a fraction of the width when max_disparity_px < 0.
  int min_disparity_px = -2;
  int max_disparity_px = -1;
  double max_disparity_fraction = 0.25;
  // The best SAD must beat the best outside +-1 disparity by this ratio.
  double uniqueness = 0.8;
  // Rows searched each side of the predicted one in the first round. On
  // the 124 sweep pairs (one round): 0 rows gives roll error rms 0.055 deg,
  // 1 gives 0.043, 2 the same at 5/3 of the search.
  int vertical_search_px = 1;
  // The rows around the predicted one are searched only within +- this of
  // the disparity the predicted row gave (its uniqueness judged there);
  // < 0: over the whole range, as the predicted row. A corner's SAD has its
  // valley at the right disparity a row off too, and a row off that finds
  // its best elsewhere is matching something else. On the 126 sweep pairs
  // (42 cases x 3 frames): roll error rms 0.0444 deg and 91 pairs within
  // 0.05 over the whole range; 0.0458 and 88 at +-2, 0.0427 and 93 at +-4,
  // 0.0425 and 96 at +-5 to +-8 (0.0424 and 96 at 7 once a predicted row
  // too near the image's edge falls back to the whole range on the rows
  // around it). 7: 15 disparities, one pass of the SAD kernels' 16 lanes.
  int around_disparity_px = 7;
  int lk_iterations = 6;
  // Lucas-Kanade stops when a step is below this, pixels: a fiftieth of a
  // pixel is well under the points' scatter (0.15 px rms on the drives);
  // 0.005-0.03 give the same roll error on the 124 sweep pairs.
  double lk_tolerance_px = 0.02;
  // A point whose Lucas-Kanade solution moved further than this from the
  // predicted row is a mismatch.
  double max_vertical_step_px = 2.5;
  // Fit: Huber threshold in pixels; points whose residual exceeds
  // outlier_px after the fit are dropped and the fit repeated.
  double huber_px = 0.15;
  double outlier_px = 0.6;
  int min_points = 10;           // fewer inliers: no refinement
  // The AVX2 + FMA kernels when the CPU has them (false: the portable ones,
  // for comparison; both give the same points to rounding).
  bool use_avx2 = true;
  std::string Check() const;
};

struct RegistrationPoint {
  cv::Point2d right;             // right-image position
  cv::Point2d left;              // matched left-image position
  bool inlier = false;
};

struct PointRefinementResult {
  bool valid = false;            // enough inliers spread over the width
  double shift_px = 0, roll_deg = 0;
  int points = 0, inliers = 0;
  double residual_px = 0;        // robust (MAD-based) scale of the inliers' residuals
  double column_spread = 0;      // standard deviation of the inliers' columns / width
};

// One candidate point of the right image and its template, kept across the
// rounds of one frame.
struct PointCandidate {
  int x = 0, y = 0;
  size_t offset = 0;            // of its gradients in the workspace's template arrays
  double mean = 0, variance = 0;  // of the template: mean, sum of squared deviations
  double hxx = 0, hxy = 0, hyy = 0, det = 0;  // Gauss-Newton Hessian of the template
  // The parts of the Lucas-Kanade right-hand side that do not change with
  // the left patch: sum of each gradient, and of each gradient times the
  // template's deviation from its mean.
  double sum_gx = 0, sum_gy = 0, gx_dev = 0, gy_dev = 0;
  int last_disparity = 0;       // found in the previous round
  bool has_template = false;    // its template is built (the first time a round needs it)
  bool template_ok = false;     // ... and can be located (a corner, not an edge)
  bool searched = false;        // a round has searched the disparity range for it
  bool matched = false;         // the previous round matched it
};

// A candidate being located by Lucas-Kanade: its position in the left
// image relative to its own (dx, dy), from the SAD match's (best_d, dy0).
struct LkTask {
  PointCandidate* candidate = nullptr;
  double dx = 0, dy = 0, dy0 = 0;
  int best_d = 0;
  bool ok = true;
};

struct PointRefinementWorkspace {
  cv::Mat left_padded, left_green, right_green;  // left_green: a view into left_padded
  std::vector<PointCandidate> candidates;
  // Template gradients, (2r+1) rows of `lanes` floats per candidate (the
  // columns past 2r+1 are zero, so whole vectors need no tail).
  std::vector<float> grad_x, grad_y;
  std::vector<float> lane_mask;                 // 1 on the patch's columns, 0 past them
  int lanes = 0;                                // floats per template row
  std::vector<uint8_t> best_score;             // candidate search: column maxima
  std::vector<uint16_t> best_row;              // ... and the first row reaching each
  double template_cos = 1, template_sin = 0;   // the roll the templates are turned by
  std::vector<uint16_t> sad;                   // SAD per disparity
  std::vector<uint8_t> splat;                  // SAD template, each pixel over 16 lanes
  std::vector<LkTask> tasks;                   // the round's matches being refined
  std::vector<RegistrationPoint> points;
  std::vector<double> residuals, weights, offsets;
  int rounds = 0;                              // rounds run since PrepareRegistrationPoints
  bool last_valid = false;                     // the last round's result was valid
  bool avx2 = false;                           // the AVX2 + FMA kernels run
};

// Picks the candidate points of the right image (one per grid cell) with
// their templates, and keeps both images' green channels. `left`, `right`:
// CV_8UC3, same size. Each template is the right image resampled on a grid
// turned by -roll_deg (the estimate the refinement starts from), so that the
// left patch is read on an unrotated grid: one set of bilinear weights
// serves all its pixels. Call once per pair, then RefineRegistrationByPoints
// once per round.
void PrepareRegistrationPoints(const cv::Mat& left, const cv::Mat& right, double roll_deg,
                               const PointRefinementOptions& options,
                               PointRefinementWorkspace& workspace);

// Refines (shift_px, roll_deg), an estimate good to about a pixel, with
// the prepared points. After a first round, each point is searched only
// within +-2 px of the disparity it had.
PointRefinementResult RefineRegistrationByPoints(double shift_px, double roll_deg,
                                                 const PointRefinementOptions& options,
                                                 PointRefinementWorkspace& workspace);

}  // namespace raven
