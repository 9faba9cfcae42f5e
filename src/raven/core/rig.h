// The stereo rig: what rig.yml holds (CONTRACT.md, "Stereo rig file").
//
// Frame (thesis Figure 1.1): origin at the optical centre of the RIGHT
// camera, x to the right, y up, z forward, metres. The left camera sits at
// x = -baseline_m (eq. 3-14: the left ray passes through x = -s).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace raven {

// A first-order corrective angle model from the cross-hair calibration
// (thesis 4.5, Figures 4.12-4.13): angle_deg = slope * pixel + intercept.
// For alpha_model the pixel is the zero-based column of a pixel centre, for
// beta_model the zero-based row; the angle is alpha (positive to the right)
// or beta (positive up), in degrees. The linear form is what the thesis
// found "more accurate and faster" than eq. 3-7 / 3-12 on real optics.
struct LinearAngleModel {
  double slope_deg_per_px = 0.0;  // degrees per pixel (beta: negative, rows grow downward)
  double intercept_deg = 0.0;     // angle at pixel coordinate 0, degrees
};

// A polynomial corrective angle model (thesis 4.5.1 recommends "a
// non-linear model"; rig.yml keys alpha_poly / beta_poly, an extension of
// CONTRACT): angle_deg = sum over (i, j) of coefficients(i, j) * un^i * vn^j,
// with the normalised pixel coordinates
//   un = (u - (W - 1) / 2) / (W / 2),  vn = (v - (H - 1) / 2) / (H / 2)
// (u, v the zero-based column and row of a pixel centre, so un, vn span
// about [-1, 1] and vn grows downward). Rows of coefficients index powers of
// un, columns powers of vn; a 4x1 matrix is a cubic in the column only.
// Unlike the linear model it can follow the barrel distortion's coupling of
// rows and columns (a row bends towards the centre at the image sides).
struct PolynomialAngleModel {
  cv::Mat coefficients;  // CV_64F, 1..8 rows x 1..8 columns, degrees
};

// One band of range-dependent first-order models, chosen by the disparity
// of the match (thesis 4.5.1: "designing multiple range calibration models
// ... selecting from different models based on disparity measurements").
// rig.yml key range_models (extension of CONTRACT): an N x 6 matrix, one
// row per band: min_disparity_px, max_disparity_px, alpha slope, alpha
// intercept, beta slope, beta intercept.
struct RangeBandModel {
  double min_disparity_px = 0.0;  // the band holds disparities in [min, max), pixels
  double max_disparity_px = 0.0;
  LinearAngleModel alpha;         // as alpha_model, for matches in this band
  LinearAngleModel beta;          // as beta_model
};

// OpenCV stereo calibration, camera 1 = left, camera 2 = right, as
// cv::stereoCalibrate and OpenCV's stereo_calib sample name them: R, T take
// a point from the left camera's frame to the right camera's frame
// (OpenCV camera axes: x right, y down, z forward).
struct OpenCvCalibration {
  cv::Mat M1, D1, M2, D2;  // 3x3 camera matrices, distortion vectors (CV_64F)
  cv::Mat R, T;            // 3x3 rotation, 3x1 translation in metres (CV_64F)
};

struct Rig {
  int image_width = 160;   // pixels
  int image_height = 120;  // pixels
  double baseline_m = 0.5; // camera separation s along x, metres (eq. 3-14)
  double hfov_deg = 57.0;  // alpha_max: full horizontal view angle (eq. 3-7); thesis cameras: 57
  double vfov_deg = 41.0;  // beta_max(0): full vertical view angle at alpha = 0 (eq. 3-11); thesis: 41
  std::optional<double> camera_height_m;        // optical centres above the ground, metres
  std::optional<LinearAngleModel> alpha_model;  // cross-hair corrective model for alpha
  std::optional<LinearAngleModel> beta_model;   // cross-hair corrective model for beta
  std::optional<OpenCvCalibration> calibration; // M1..T: undistort + rectify path
  // Extensions of CONTRACT (optional rig.yml keys alpha_poly, beta_poly,
  // range_models). Precedence for each angle in the view-angle model:
  // range_models (band chosen by disparity) > *_poly > *_model > eq. 3-7/3-12.
  std::optional<PolynomialAngleModel> alpha_poly;  // polynomial model for alpha
  std::optional<PolynomialAngleModel> beta_poly;   // polynomial model for beta
  std::vector<RangeBandModel> range_models;        // sorted by disparity, disjoint; empty = none

  // Empty when the rig is usable; otherwise a message that names the bad
  // field ("baseline_m must be > 0, got -0.5").
  std::string Check() const;
};

}  // namespace raven
