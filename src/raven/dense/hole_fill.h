// After the checks: speckle removal and the filling of rejected pixels.
// Both work on the CV_32FC1 disparity map with kUnknownDisparity (+inf)
// where there is none, and keep the CV_8UC1 PixelStatus map in step.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/dense/worker_pool.h"

namespace raven::dense {

// Rejects (as PixelStatus::kSpeckle) the connected regions of at most
// max_size pixels in which 4-neighbours differ by at most max_diff_px: small
// islands that disagree with their surroundings are usually mismatches
// (Hirschmüller 2008, 4.2). Disparities are compared in 1/16 px, as OpenCV's
// matchers store them. Returns the number of pixels rejected; max_size <= 0
// does nothing.
//
// The reference: cv::filterSpeckles on a 16-bit copy (a breadth-first fill,
// one pixel at a time). fixed_point and buffer are scratch kept by the caller.
int RemoveSpeckles(cv::Mat& disparity, cv::Mat& status, int max_size, double max_diff_px, cv::Mat& fixed_point,
                   cv::Mat& buffer);

// The same regions found on image strips in parallel: each row cut into
// runs of connected pixels, runs joined with the touching runs of the row
// above by union-find (region sizes kept at the roots), the strips then
// joined along their borders, and the runs of small regions rejected, on the
// pool's threads. Connected regions are a property of the image, so the
// result is RemoveSpeckles's for any number of threads (tests); working on
// runs, not pixels, it is also cheaper than it on one thread. Owns its
// buffers (allocated per image size).
class SpeckleFilter {
 public:
  int Run(cv::Mat& disparity, cv::Mat& status, int max_size, double max_diff_px, WorkerPool& pool);

 private:
  int32_t Find(int32_t i) const;
  void Union(int32_t a, int32_t b);
  std::vector<int32_t> parent_;  // union-find forest over runs (indexed by their first pixel)
  std::vector<int32_t> size_;    // region sizes, valid at the roots
  std::vector<int32_t> run_;     // each pixel's run (its first pixel's index); -1: unknown
  std::vector<std::vector<int>> rows_;  // per thread: two rows of fixed-point disparities
  std::vector<int> removed_;            // per thread
};

// HoleFill::kBackground: every run of unknown pixels in a row takes the
// smaller of the disparities known just to its left and just to its right
// (each side's value: the smallest of up to 3 consecutive known pixels
// beyond the run, because the pixel at an occlusion's edge often matched half on the
// foreground); where the row has known pixels on one side only, that side's.
// Rows without any known pixel are then filled the same way along columns. Smaller disparity
// is farther away: a pixel that only one camera sees lies beside a
// foreground edge on the background (Hirschmüller 2008, 4.3), and the
// border columns that the other camera does not see continue the nearest
// surface. Filled pixels get PixelStatus::kFilled. Returns how many.
int FillHolesBackground(cv::Mat& disparity, cv::Mat& status);
// Its two passes, for image strips: the row pass on rows [y0, y1), then
// (once, after every strip is done) the column pass.
int FillHoleRows(cv::Mat& disparity, cv::Mat& status, int y0, int y1);
int FillHoleColumns(cv::Mat& disparity, cv::Mat& status);

}  // namespace raven::dense
