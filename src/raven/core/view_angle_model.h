// The thesis's view-angle camera model and depth map transformation (3.7).
//
// Pixel coordinates: (u, v) = (column, row) of a pixel CENTRE, zero-based,
// continuous (OpenCV convention). The thesis indexes the LEFT EDGE of a pixel
// (k in eq. 3-2), so eq. 3-7 is evaluated at k = u + 1/2; this removes the
// half-pixel bias of the printed form and makes the model symmetric about
// the image centre (W-1)/2.
//
// Angles: alpha is the horizontal view angle, positive to the right (towards
// +x); beta the vertical view angle, positive up (towards +y); radians.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "raven/core/rig.h"

namespace raven {

// Why a triangulation produced no point: expected per-measurement outcomes.
enum class TriangulationStatus {
  kOk,
  kParallelRays,  // zero disparity: the rays meet at infinity
  kBehindRig,     // negative disparity: the rays meet behind the cameras
};

struct Triangulation {
  TriangulationStatus status = TriangulationStatus::kOk;
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();  // thesis frame (Figure 1.1), metres
};

// A 3-D point seen by both cameras.
struct StereoProjection {
  double u_right = 0, v_right = 0;  // right-image pixel (reference image)
  double u_left = 0, v_left = 0;    // left-image pixel
  double disparity_px() const { return u_left - u_right; }
};

// Normalised pixel coordinates of a PolynomialAngleModel (rig.h):
// un = (u - (W-1)/2) / (W/2), vn = (v - (H-1)/2) / (H/2).
Eigen::Vector2d NormalisedPixel(const Rig& rig, double u, double v);

// sum of coefficients(i, j) un^i vn^j (degrees for the rig's models).
double EvaluatePolynomial(const cv::Mat& coefficients, double un, double vn);

// The band of range_models for a disparity: the one holding it, else the
// nearest (disparities below the first band use the first, above the last
// the last). nullptr when there are no bands.
const RangeBandModel* SelectRangeBand(const std::vector<RangeBandModel>& bands,
                                      double disparity_px);

// The thesis's ideal spherical-to-planar mapping (Figure 3.8), optionally with
// the cross-hair corrective models of 4.5 in place of eq. 3-7 / 3-12. Both
// cameras share it: they are assumed identical and aimed parallel (1.4).
class ViewAngleModel {
 public:
  // Throws std::invalid_argument when rig.Check() fails.
  explicit ViewAngleModel(const Rig& rig);

  // eq. 3-7: alpha = atan((2k/n - 1) tan(alpha_max/2)), k = u + 1/2, n = width.
  // With rig.alpha_model: alpha = slope * u + intercept (4.5, Figure 4.12).
  double AlphaFromColumn(double u) const;
  double ColumnFromAlpha(double alpha) const;

  // eq. 3-11: beta_max(alpha) = 2 atan(tan(beta_max(0)/2) cos(alpha)).
  double BetaMax(double alpha) const;

  // eq. 3-12, beta = atan((1 - 2j/m) tan(beta_max(0)/2) cos(alpha)),
  // j = v + 1/2, m = height. The thesis prints the factor as (1/2 - j/m),
  // which contradicts its own eq. 3-11 at the top row (j = 0 must give
  // beta_max(alpha)/2); we use the form consistent with 3-10 and 3-11. Note
  // that the printed factor halves tan(beta): fitting it to real data needs
  // tan(beta_eff/2) = 2 tan(41°/2), i.e. beta_eff = 73.6°, which is exactly
  // the "effective" vertical view angle of eq. 4-1.
  // With rig.beta_model: beta = slope * v + intercept (Figure 4.13).
  double BetaFromRow(double v, double alpha) const;
  double RowFromBeta(double beta, double alpha) const;

  // The printed eq. 3-12 (factor 1/2 - j/m), kept to reproduce the thesis's
  // Table 4.1 and eq. 4-1 analysis.
  double BetaFromRowAsPrinted(double v, double alpha) const;

  // The general pixel -> angle mapping that TriangulatePixel and Project use
  // (radians), for a pixel (u, v) of either image in a match of disparity
  // disparity_px. Per angle, the first the rig holds of: the range band
  // chosen by the disparity (rig.range_models, thesis 4.5.1), the
  // polynomial model (alpha_poly / beta_poly), the linear model
  // (alpha_model / beta_model, 4.5), eq. 3-7 / eq. 3-12. Without range
  // bands the disparity is ignored. With no polynomial and no bands these
  // equal AlphaFromColumn(u) and BetaFromRow(v, alpha).
  double AlphaAt(double u, double v, double disparity_px) const;
  double BetaAt(double u, double v, double disparity_px) const;

  // Inverse of (AlphaAt, BetaAt) for one disparity: the pixel (u, v) whose
  // angles are (alpha, beta). Closed form for eq. 3-7/3-12 and the linear
  // models (never empty); Newton's method for polynomials (to 1e-10 px),
  // empty when it does not converge or leaves the image by more than its size.
  std::optional<Eigen::Vector2d> PixelAt(double alpha, double beta, double disparity_px) const;

  // eq. 3-19 from the right-image angles (alpha1, beta1) and the left-image
  // angle alpha2. Evaluated in the algebraically equivalent tangent form
  //   x = s t1 / (t2 - t1),  z = s / (t2 - t1),  y = tan(beta1) z / cos(alpha1)
  // (t = tan alpha; multiply 3-19's numerators and denominators by t1 t2),
  // which has no singularity at alpha = 0 where cot() is infinite.
  Triangulation Triangulate(double alpha1, double alpha2, double beta1) const;
  // Eq. 3-19 from tan(alpha1), tan(alpha2) and tan(beta1) / cos(alpha1).
  Triangulation TriangulateTangents(double tan_alpha1, double tan_alpha2,
                                    double tan_beta1_over_cos_alpha1) const;

  // Pixel form: right-image pixel (u, v) and disparity (left column u + d,
  // same row): alpha1 = AlphaAt(u, v, d), alpha2 = AlphaAt(u + d, v, d),
  // beta1 = BetaAt(u, v, d). With a polynomial alpha, which depends on the
  // row, alpha2 is evaluated at the row the triangulated point has in the
  // left image (found by fixed-point iteration), so that a point projected
  // by Project() triangulates back exactly.
  Triangulation TriangulatePixel(double u_right, double v_right, double disparity_px) const;

  // The right camera's ray through pixel (u, v) at that disparity (which
  // selects a range band, when the rig has them): (tan(alpha1),
  // tan(beta1) / cos(alpha1), 1), the direction every point
  // TriangulatePixel(u, v, d) gives lies on, at its z (eq. 3-19: x = t1 z,
  // y = tan(beta1) z / cos(alpha1)). Needs no left-image angle, so no row
  // search: what depth mapping needs at a window's edges, which it puts at
  // the centre's depth. Empty when alpha1 is not inside +-90 degrees.
  std::optional<Eigen::Vector3d> RightRay(double u_right, double v_right, double disparity_px) const;

  // Inverse of TriangulatePixel: project a point (thesis frame) into both
  // images. Empty when the point is not in front of both cameras (z <= 0)
  // or a polynomial model cannot be inverted there. With range bands, the
  // band is the one that holds the resulting disparity (if no band is
  // consistent, which can only happen at a band edge, the band selected by
  // the projection of the band whose disparity falls nearest to it).
  std::optional<StereoProjection> Project(const Eigen::Vector3d& point_m) const;

  const Rig& rig() const { return rig_; }

 private:
  // Angles without range bands (polynomial > linear > eq. 3-7 / 3-12).
  double AlphaNoBand(double u, double v) const;
  double BetaNoBand(double u, double v) const;
  std::optional<StereoProjection> ProjectWithBand(const Eigen::Vector3d& point_m,
                                                  double band_disparity_px) const;

  Rig rig_;
  double tan_half_hfov_;
  double tan_half_vfov_;
};

}  // namespace raven
