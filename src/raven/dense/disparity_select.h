// From the aggregated costs S(p, d) to a disparity map: winner-takes-all
// (Hirschmüller 2008, 3.3), uniqueness, subpixel refinement, the right
// image's winners and the left-right consistency check (his 3.4), and what
// the rejected pixels were (occlusion or mismatch) for the hole filling.
// Every function works on rows [y0, y1) so that the matcher can split an
// image into strips.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/dense/dense_options.h"
#include "raven/dense/sgm.h"

namespace raven::dense {

// Unknown disparity: +inf in float maps (the PFM convention of the
// CONTRACT), INT16_MIN in the 16-bit integer maps.
inline constexpr float kUnknownDisparity = std::numeric_limits<float>::infinity();
inline constexpr int16_t kNoDisparity = std::numeric_limits<int16_t>::min();

// Why a pixel has no disparity (CV_8UC1 status maps).
enum class PixelStatus : uint8_t {
  kValid = 0,
  kNoCandidate = 1,  // no valid disparity at all (e.g. left border, x < min_disparity)
  kBandEdge = 2,     // the winner is at the edge of a coarse-to-fine band: the true one may lie beyond it
  kNotUnique = 3,    // a distant disparity costs nearly as little (uniqueness)
  kOccluded = 4,     // left-right check failed and the right image sees something nearer there
  kMismatch = 5,     // left-right check failed otherwise
  kSpeckle = 6,      // in a small disconnected region (speckle filter)
  kFilled = 7,       // was rejected, then filled
};

struct SelectParams {
  Subpixel subpixel = Subpixel::kEquiangular;
  int uniqueness_percent = 0;  // DenseOptions::uniqueness_percent
};

// Winners of rows [y0, y1), from the aggregated sum (SgmAggregator::sum()).
// Left reference: disparity (CV_32FC1, subpixel, kUnknownDisparity where
// rejected), winner (CV_16SC1, the integer winner, also where uniqueness or
// band edge rejected it; kNoDisparity where there is no candidate) and status
// (CV_8UC1 PixelStatus). When right_winner is given, also the right image's
// integer winners from the same sum, in the same pass over it: for right
// pixel xr the disparity d with the smallest S(xr + d, d) over the left pixels
// whose band holds d (ties: the first in a fixed scan order); CV_16SC1, kNoDisparity where no
// left pixel sees it. Matrices sized problem.height x problem.width by the
// caller; scratch: a per-thread buffer.
void SelectRows(const uint16_t* sum, const SgmProblem& problem, const SelectParams& params, int y0, int y1,
                cv::Mat& disparity, cv::Mat& winner, cv::Mat& status, cv::Mat* right_winner,
                std::vector<int16_t>& scratch);
// The same for row y alone, from that row's S (an SgmRowSink's sum_row).
void SelectRow(const uint16_t* sum_row, const SgmProblem& problem, const SelectParams& params, int y,
               cv::Mat& disparity, cv::Mat& winner, cv::Mat& status, cv::Mat* right_winner,
               std::vector<int16_t>& scratch);

// Left-right check of rows [y0, y1): a valid left pixel x with winner d is
// rejected when |right_winner(x - d) - d| > tolerance_px, as kOccluded when
// the right winner is larger (the right pixel belongs to a nearer surface
// that hides x from the right camera), else as kMismatch.
void LeftRightCheckRows(const cv::Mat& winner, const cv::Mat& right_winner, int tolerance_px, int y0, int y1,
                        cv::Mat& disparity, cv::Mat& status);

}  // namespace raven::dense
