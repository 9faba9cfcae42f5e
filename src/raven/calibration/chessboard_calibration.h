// Stereo calibration from chessboard pairs with OpenCV (the modern
// counterpart of the thesis's cross-hair procedure): corners by
// cv::findChessboardCorners + cv::cornerSubPix, each camera by
// cv::calibrateCamera, both by cv::stereoCalibrate, rectification by
// cv::stereoRectify, written as rig.yml's M1..T (CONTRACT: camera 1 = left).
//
// What makes it better than OpenCV's stereo_calib sample (RMS 0.634 px,
// "average epipolar err" 0.445 px on the sample's own pairs):
//  - cornerSubPix's window scaled to the board as imaged (a fraction of the
//    smallest corner spacing) instead of a fixed 11 (a 23x23 px window):
//    on foreshortened views the fixed window reaches the neighbouring
//    corners and biases the fit (pair 02 of the sample: 1.2 px per-view RMS
//    with 11, 0.2 px with the scaled window);
//  - each camera calibrated alone first (its own focal lengths, principal
//    point, k1 k2 p1 p2 k3: the sample ties both cameras' focal lengths,
//    fixes the aspect ratio and zeroes the tangential terms), then the
//    stereo pair refined jointly from there (or, with
//    refine_intrinsics = false, only R and T with the intrinsics fixed);
//  - pairs whose per-view error is far above the others' rejected and the
//    calibration redone (one round), so one bad detection cannot tilt R.
// The epipolar error is measured the rigorous way (CONTRACT): each corner
// undistorted and rectified with cv::undistortPoints(M, D, R1/R2, P1/P2),
// iterated to convergence, then the mean |row_left - row_right|. The sample's
// own measure (sum of both points' distances to each other's epipolar line,
// after undistortion) is reported too, for a like-for-like comparison.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/core/rig.h"

namespace raven::calibration {

struct ChessboardPairFiles {
  std::string key;          // the digits shared by the two names ("07")
  std::string left, right;  // paths
};

struct ChessboardImageList {
  std::vector<ChessboardPairFiles> pairs;  // sorted by key (numerically)
  std::vector<std::string> unpaired;       // files with no partner, or a key used twice
};

// The files DIR/left*.{png,jpg,jpeg} and DIR/right*.{png,jpg,jpeg}
// (extension case-insensitive), paired by the digits in their names:
// left07.jpg with right07.jpg (OpenCV's sample naming). Throws
// std::runtime_error naming DIR when it is not a readable folder or holds
// no pair.
ChessboardImageList ListChessboardPairs(const std::string& dir);

enum class DistortionModel {
  kRadial,            // k1, k2 (p1 = p2 = k3 = 0)
  kRadialTangential,  // k1, k2, p1, p2, k3: OpenCV's default five
  kRational,          // k1..k6 + p1, p2: CALIB_RATIONAL_MODEL, for wide-angle lenses
};
const char* ToString(DistortionModel model);

struct ChessboardOptions {
  cv::Size board{9, 6};  // inner corners per row x per column (OpenCV's sample: 9x6)
  // Side of one square, metres: sets the scale of T (the baseline). 1 =
  // ranges in square units (OpenCV's sample does not state its squares).
  double square_m = 1.0;
  DistortionModel distortion = DistortionModel::kRadialTangential;
  // stereoCalibrate refines the per-camera intrinsics with R and T (true)
  // or keeps them fixed (CALIB_FIX_INTRINSIC). Refining measured better on
  // the sample (0.10 vs 0.13 px epipolar).
  bool refine_intrinsics = true;
  // cornerSubPix half-window as a fraction of the smallest distance between
  // neighbouring corners in that image, capped by max_subpix_half_window_px.
  // 0.3 keeps the window inside the corner's own squares under strong
  // foreshortening; 0.4 already reaches the neighbours on the sample.
  double subpix_window_fraction = 0.3;
  int max_subpix_half_window_px = 11;  // the sample's fixed value, pixels
  int min_subpix_half_window_px = 2;   // tiny boards (160x120 cameras), pixels
  // A pair whose per-view stereo RMS exceeds outlier_factor x the median of
  // all pairs is dropped and the calibration redone once; 0 = keep all.
  double outlier_factor = 2.5;
  int min_pairs = 3;  // fewer usable pairs is an error
  // cv::stereoRectify's free scaling for the epipolar measure; 0 as the
  // pipeline rectifies (RectifiedStereoOptions).
  double rectify_alpha = 0.0;
  std::string Check() const;
};

struct ChessboardPairReport {
  std::string key, left, right;
  bool found = false;    // the board was found in both images
  bool used = false;     // it entered the final calibration
  std::string reason;    // why not (not found in left/right, outlier, size)
  double rms_left_px = 0, rms_right_px = 0;  // per-view RMS of the final (or last) stereo fit
  double epipolar_px = 0;  // this pair's mean |row difference| after rectification
};

struct ChessboardResult {
  Rig rig;                   // image size, baseline |T|, hfov/vfov from M2, M1..T
  int pairs_found = 0;
  int pairs_used = 0;
  double rms_px = 0;             // cv::stereoCalibrate's RMS reprojection error
  double epipolar_px = 0;        // CONTRACT: mean |row_left - row_right| after rectification
  double sample_epipolar_px = 0; // OpenCV stereo_calib's "average epipolar err" measure
  double rms_left_px = 0, rms_right_px = 0;  // per-camera cv::calibrateCamera RMS
  std::vector<ChessboardPairReport> pairs;
};

// Corners of a board in a grey image, refined to subpixel (nullopt when the
// board is not found; the image is also tried at twice its size, as the
// sample does, which finds boards in small images). Throws
// std::invalid_argument for a non-CV_8UC1 image or bad options.
std::optional<std::vector<cv::Point2f>> FindChessboard(const cv::Mat& gray,
                                                       const ChessboardOptions& options);

// Calibrates from the listed pairs. Throws std::runtime_error naming the
// file when an image cannot be read or has another size than the first,
// and when fewer than min_pairs pairs are usable.
ChessboardResult CalibrateChessboard(const ChessboardImageList& images,
                                     const ChessboardOptions& options = {});

}  // namespace raven::calibration
