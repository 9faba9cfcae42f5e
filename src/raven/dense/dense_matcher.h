// Dense disparity for a rectified stereo pair: census cost, semi-global
// aggregation, winner-takes-all with subpixel refinement, uniqueness and
// left-right checks, speckle removal and hole filling, coarse to fine.
//
// The thesis (Formwalt 2000, 3.6) matched only the windows that histogram
// zooming selected, because a dense search did not fit a frame time in 2000;
// this stage gives the dense depth map that users of today's stereo systems
// expect, for `raven disparity` and a live depth view.
//
// Coarse to fine. A pyramid of half-size images (2x2 means, pyramid.h);
// the coarsest level searches the whole scaled range, every finer level only
// a band of DenseOptions::band_px disparities per pixel centred on twice the
// coarser level's (hole-filled) answer. Searching 16 instead of 128
// disparities at full size is what makes the matcher faster than a full SGM;
// the banded levels need only the two horizontal paths (band_paths), so no
// cost volume is stored for them; winners on a band's edge are rejected, and
// the uniqueness and left-right checks run on the full-size level only
// (sgm.h, disparity_select.h). With pyramid_levels = 0 it is a plain
// full-range SGM at full size.
//
// Output convention (CONTRACT): left-reference disparity d, positive, left
// column x matching right column x - d; +inf where unknown.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/dense/census.h"
#include "raven/dense/dense_options.h"
#include "raven/dense/hole_fill.h"
#include "raven/dense/sgm.h"
#include "raven/dense/worker_pool.h"

namespace raven::dense {

struct DenseStats {
  int width = 0, height = 0;  // full-size image, pixels
  int levels = 1;              // pyramid levels used (1: no coarse level)
  int coarse_width = 0, coarse_height = 0;  // the coarsest level, pixels
  // Pixel counts at full size, by outcome (PixelStatus, before filling).
  int valid = 0;          // passed every check
  int no_candidate = 0;   // no disparity possible (left image border)
  int band_edge = 0;
  int not_unique = 0;
  int occluded = 0;       // left-right check, occlusion
  int mismatch = 0;       // left-right check, mismatch
  int speckle = 0;
  int filled = 0;         // rejected pixels given a value by hole filling
  // Wall-clock milliseconds of the steps, summed over the levels: census
  // (with the pyramid), matching (cost volume, aggregation, winners and the
  // left-right check, which run row by row together), post-processing
  // (speckles, hole filling, the finer levels' bands).
  double census_ms = 0, match_ms = 0, post_ms = 0, total_ms = 0;
};

struct DenseResult {
  cv::Mat disparity_px;  // CV_32FC1, left-reference, kUnknownDisparity (+inf) where unknown
  cv::Mat status;        // CV_8UC1 PixelStatus per pixel (kFilled where hole filling gave a value)
  DenseStats stats;
};

// Owns the per-resolution buffers (pyramid, census planes, cost volumes) and
// its worker threads: after the first frame of a size, Compute allocates
// nothing of its own. Per frame of a video or a live display:
//
//   raven::dense::DenseOptions options;
//   options.max_disparity = 127;  // OpenCV's numDisparities = 128
//   options.threads = 2;
//   raven::dense::DenseMatcher matcher(options);  // once
//   raven::dense::DenseResult result;             // once, reused
//   matcher.Compute(left, right, result);         // per frame, no allocation once warm
//
// For a colour-mapped BGR image of the result in the same call, see
// DenseDepthView (dense_outputs.h), which `raven run --dense` is meant to use.
class DenseMatcher {
 public:
  // Throws std::invalid_argument when options.Check() fails.
  explicit DenseMatcher(const DenseOptions& options);
  ~DenseMatcher();
  DenseMatcher(const DenseMatcher&) = delete;
  DenseMatcher& operator=(const DenseMatcher&) = delete;

  const DenseOptions& options() const { return options_; }

  // left, right: a rectified pair, the same size, CV_8UC1 or CV_8UC3 (BGR).
  // Throws std::invalid_argument on other images. result's matrices are
  // reused when their size fits, and written in place: clone them to keep a
  // frame's map across calls with the same result.
  void Compute(const cv::Mat& left, const cv::Mat& right, DenseResult& result);
  DenseResult Compute(const cv::Mat& left, const cv::Mat& right);

  // The number of pyramid levels Compute uses for an image of this width
  // (1 + coarse levels).
  int LevelsFor(int width, int height) const;

 private:
  struct Level;
  void PrepareLevels(cv::Size size);
  void RunLevel(int index, bool finest, DenseStats& stats);
  void MakeBands(int index);

  DenseOptions options_;
  WorkerPool pool_;
  std::vector<std::unique_ptr<Level>> levels_;  // [0] full size, back() coarsest
  cv::Size prepared_size_;
  std::vector<std::vector<int16_t>> right_scratch_;  // per thread
  SpeckleFilter speckles_;
  std::vector<std::array<int, 8>> status_counts_;  // per thread, finest level
  std::vector<int> fill_counts_;                   // per thread
};

}  // namespace raven::dense
