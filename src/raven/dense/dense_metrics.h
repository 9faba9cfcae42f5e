// How good a dense disparity map is against ground truth, the Middlebury
// and KITTI ways, and the loading of a Middlebury pair with its truth (the
// Aloe pair that OpenCV's samples ship: scripts/fetch_samples.sh).
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

namespace raven::dense {

struct DisparityErrorStats {
  double threshold_px = 2.0;  // the bad-N threshold used
  int known = 0;      // pixels with ground truth
  int estimated = 0;  // known pixels that have an estimate (finite)
  int bad = 0;        // known pixels missing an estimate or off by more than threshold_px (Middlebury bad-N)
  int d1_bad = 0;     // known pixels missing or off by more than 3 px AND more than 5 % (KITTI D1)
  double sum_abs_error_px = 0;  // over estimated pixels

  double bad_rate() const { return known ? static_cast<double>(bad) / known : 0.0; }
  double d1_rate() const { return known ? static_cast<double>(d1_bad) / known : 0.0; }
  double coverage() const { return known ? static_cast<double>(estimated) / known : 0.0; }
  double mean_abs_error_px() const { return estimated ? sum_abs_error_px / estimated : 0.0; }
};

// estimate: CV_32FC1, non-finite where unknown. truth: CV_32FC1, unknown
// where <= 0 or non-finite (Middlebury PNG truth has 0 for unknown).
// Missing estimates count as bad in both rates, as in the Middlebury table's
// "all" column with invalid pixels counted. Throws std::invalid_argument on
// mismatched sizes or types.
DisparityErrorStats EvaluateDisparity(const cv::Mat& estimate, const cv::Mat& truth, double threshold_px);

struct StereoPairWithTruth {
  cv::Mat left, right;  // CV_8UC3 BGR
  cv::Mat truth_px;     // CV_32FC1 left-reference disparity, 0 where unknown
};

// Reads left, right (any format cv::imread reads) and an 8- or 16-bit PNG
// truth whose value / truth_scale is the disparity, 0 unknown (Aloe:
// truth_scale 1). downscale 2: images resized to half with INTER_AREA, the
// truth averaged over each 2x2 block the same way (known only where all four
// are) and halved; 1: as read. Throws std::runtime_error naming the file.
StereoPairWithTruth LoadStereoPairWithTruth(const std::filesystem::path& left, const std::filesystem::path& right,
                                            const std::filesystem::path& truth, double truth_scale = 1.0,
                                            int downscale = 1);

// A truth image from a file: .pfm (inf unknown -> 0) or PNG as above.
cv::Mat ReadDisparityTruth(const std::filesystem::path& path, double truth_scale = 1.0);

// Halves images (INTER_AREA) and truth (2x2 mean where all known, halved).
void HalveStereoPairWithTruth(StereoPairWithTruth& pair);

}  // namespace raven::dense
