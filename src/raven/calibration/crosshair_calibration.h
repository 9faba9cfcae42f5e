// The thesis's cross-hair calibration (4.5, Figure 4.11): stereo captures of
// a single-point target at surveyed positions, reduced to the target's
// pixel in each image, compared with the true view angles, and fitted with
// first-order least-squares models of alpha and beta (Figures 4.12-4.13,
// the effective alpha_max and beta_max(0) of eq. 4-1); plus what its 4.5.1
// recommends (range-dependent models chosen by disparity, a non-linear
// model) and, for comparison, OpenCV's full camera model calibrated from
// the same known 3-D points.
//
// Errors are reported as the thesis's Table 4.1 does: per target the
// absolute x, y and z errors divided by the target's straight-line distance
// from the right camera, averaged over the targets.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "raven/calibration/angle_fit.h"
#include "raven/calibration/crosshair_extraction.h"
#include "raven/core/rig.h"
#include "raven/core/stereo_geometry.h"

namespace raven::calibration {

// One capture: the surveyed target and where it was found in each image.
struct CrosshairSample {
  int64_t frame = 0;                                   // truth.jsonl frame number
  std::string id;                                      // truth object id ("crosshair-7")
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // true centre, thesis frame (Figure 1.1)
  cv::Point2d right_px, left_px;                       // extracted centres, raw pixels
  double disparity_px() const { return left_px.x - right_px.x; }
};

struct CrosshairSequenceOptions {
  CrosshairExtractionOptions extraction;  // search_window is set per image (below)
  // Half-size of the search window around the target's projection through
  // the nominal rig, as a fraction of the image width; 0 = the whole image.
  // 0.2 (32 px at 160) covers the nominal model's few-pixel error (wrong
  // view-angle rating, fisheye, misalignment) with a wide margin.
  double search_radius_fraction = 0.2;
  // Largest accepted |row_left - row_right| of one target, fraction of the
  // image height: more means one image found something else. 0.1 = 12 px
  // at 120 rows, ten times the thesis rig's vertical misalignment.
  double max_row_difference_fraction = 0.1;
  std::string Check() const;
};

struct CrosshairSequence {
  Rig rig;                               // DIR/rig.yml (the nominal rig)
  std::vector<CrosshairSample> samples;  // one per usable frame, in frame order
  std::vector<std::string> skipped;      // one line per unusable frame, naming it and why
  int frames = 0;                        // truth lines read
};

// One pair: finds the cross in both images (CV_8UC3 or CV_8UC1, the rig's
// size), searching around the projection of position_m through the ideal
// (nominal) rig, and checks that the two finds can be the same point. On
// failure returns nullopt and sets *why (when given) to a reason.
std::optional<CrosshairSample> ExtractCrosshairSample(const Rig& rig, const cv::Mat& left,
                                                      const cv::Mat& right,
                                                      const Eigen::Vector3d& position_m,
                                                      const CrosshairSequenceOptions& options,
                                                      std::string* why = nullptr);

// Reads a sequence folder (CONTRACT "Stereo sequence folder"): DIR/rig.yml,
// DIR/truth.jsonl with each frame's single target (label "crosshair"), and
// the pairs DIR/left, DIR/right (paired by name, frame k = k-th name). A
// frame without exactly one crosshair object, whose images are missing or
// unreadable, or where the cross is not found in both images, is skipped
// with a reason. Throws std::runtime_error naming the file when the rig,
// the truth or the image folders cannot be read, and std::invalid_argument
// for bad options.
CrosshairSequence ReadCrosshairSequence(const std::string& dir,
                                        const CrosshairSequenceOptions& options = {});

// ---- Ranging the targets ----------------------------------------------

struct RelativeErrors {
  double x = 0, y = 0, z = 0;  // mean |error| / straight-line distance, fractions
  int targets = 0;             // samples ranged (in the means)
  int failed = 0;              // samples whose triangulation failed (not in the means)
};

// How one sample is ranged: its raw pixels -> a point.
using Ranger = std::function<Triangulation(const CrosshairSample&)>;

RelativeErrors MeasureRelativeErrors(const std::vector<CrosshairSample>& samples,
                                     const Ranger& ranger);

// What the pipeline computes for a match at raw right pixel right_raw whose
// partner is at raw left pixel left_raw. View-angle geometry: the pipeline
// matches raw images along a row, so TriangulatePixel(u_r, v_r, u_l - u_r).
// Rectified geometry: both points are undistorted and rectified (cv::
// undistortPoints with the rig's M, D and the geometry's R1/P1, R2/P2,
// iterated to convergence), then triangulated from the rectified right pixel
// and the rectified column difference.
Triangulation RangeRawMatch(const StereoGeometry& geometry, const cv::Point2d& right_raw,
                            const cv::Point2d& left_raw);

// A Ranger over RangeRawMatch; geometry must outlive it.
Ranger GeometryRanger(const StereoGeometry& geometry);

// ---- Fitting ----------------------------------------------------------

struct CrosshairFitOptions {
  // Degree of the polynomial alpha and beta models (4.5.1's non-linear
  // model). 3: the lowest that follows barrel distortion, which is cubic in
  // the image coordinates (x (1 + k1 r^2)); it needs 10 samples per angle.
  int polynomial_degree = 3;
  // Bands of the range-dependent first-order models (4.5.1), chosen by
  // disparity with about equal numbers of targets in each. 2: near and far
  // halves of the thesis's 1.5-3 m set, 15 targets x 2 images per band.
  int range_bands = 2;
  // Pool the left image's samples (at the left pixel, with the left
  // camera's true alpha) into the alpha fits, as the thesis's identical
  // cameras allow: doubles the columns covered, and the left columns are the
  // ones alpha2 of eq. 3-19 is read at. Beta is fitted on the right image
  // only: beta1 is the only vertical angle eq. 3-19 uses, and a vertical
  // misalignment of the left camera would bias it.
  bool alpha_from_both_cameras = true;
  std::string Check() const;
};

struct CrosshairModels {
  LinearAngleFit alpha_linear, beta_linear;   // 4.5's first-order fits (Figures 4.12, 4.13)
  PolynomialAngleFit alpha_poly, beta_poly;   // 4.5.1's non-linear model
  std::vector<RangeBandModel> range_bands;    // 4.5.1's range-dependent models
  double effective_alpha_max_deg = 0;         // eq. 4-1 (the thesis: 55.023)
  double effective_beta_max_deg = 0;          // eq. 4-1 with eq. 3-12 as corrected (view_angle_model.h)
  double effective_beta_max_printed_deg = 0;  // ... with eq. 3-12 as printed (the thesis: 73.610)
};

// The true angle samples of a set: alpha at the right (and, when pooled,
// left) pixels, beta at the right pixels. Exposed for tests and reports.
std::vector<AngleSample> AlphaSamples(const Rig& rig, const std::vector<CrosshairSample>& samples,
                                      bool both_cameras);
std::vector<AngleSample> BetaSamples(const std::vector<CrosshairSample>& samples);

// All the view-angle models of the set. Throws std::invalid_argument when
// there are too few samples for a fit (a band needs 2 targets, the
// polynomial its number of terms).
CrosshairModels FitCrosshairModels(const Rig& rig, const std::vector<CrosshairSample>& samples,
                                   const CrosshairFitOptions& options = {});

// The models a rig.yml can carry for the view-angle path.
enum class CrosshairModel {
  kLinear,      // alpha_model / beta_model (CONTRACT; the thesis's 4.5)
  kRangeBands,  // range_models (+ the linear models as the CONTRACT fallback)
  kPolynomial,  // alpha_poly / beta_poly (+ the linear models)
  kOpenCv,      // M1..T from the known 3-D points (+ the linear models)
};
const char* ToString(CrosshairModel model);

// rig without any corrective model or calibration: the ideal model of 3.7.
Rig IdealRig(const Rig& rig);

// rig ranging with `which`: always the linear alpha_model / beta_model
// (the CONTRACT keys), hfov_deg / vfov_deg set to the effective view angles
// of eq. 4-1, plus the chosen extension. kOpenCv needs `opencv`.
Rig RigWithModel(const Rig& rig, const CrosshairModels& models, CrosshairModel which,
                 const std::optional<OpenCvCalibration>& opencv = std::nullopt);

// ---- OpenCV's model from the same targets ------------------------------

struct KnownPointsCalibration {
  OpenCvCalibration calibration;  // camera 1 = left, 2 = right (CONTRACT)
  double rms_px = 0;              // cv::stereoCalibrate's RMS reprojection error
};

// The targets as one non-coplanar calibration object seen once by each
// camera: cv::calibrateCamera per camera (intrinsic guess from the rig's
// view angles; k1, k2 free, k3 and tangential terms fixed at 0: 60 points do
// not support more; principal points held at the image centres, which the
// thesis's calibration mode aims at the surveyed axis), then
// cv::stereoCalibrate refining all of it together.
// Throws std::invalid_argument with fewer than 12 samples.
KnownPointsCalibration CalibrateFromKnownPoints(const Rig& rig,
                                                const std::vector<CrosshairSample>& samples);

// ---- The whole procedure (raven calibrate crosshair) --------------------

struct CrosshairCalibrationOptions {
  CrosshairFitOptions fit;
  // Which model the written rig ranges with (the linear models are always
  // written too). kPolynomial: the most accurate of the view-angle models
  // on the thesis-like set (see README, Table 4.1).
  CrosshairModel model = CrosshairModel::kPolynomial;
  std::string Check() const;
};

struct CrosshairCalibrationResult {
  Rig rig;                // the rig to write: the input rig with the fitted models
  CrosshairModels models;
  std::optional<KnownPointsCalibration> opencv;  // when model == kOpenCv
  RelativeErrors before;  // IdealRig(rig) ranged the way the pipeline would
  RelativeErrors after;   // the written rig ranged the way the pipeline would
};

CrosshairCalibrationResult CalibrateCrosshair(const Rig& rig,
                                              const std::vector<CrosshairSample>& samples,
                                              const CrosshairCalibrationOptions& options = {});

}  // namespace raven::calibration
