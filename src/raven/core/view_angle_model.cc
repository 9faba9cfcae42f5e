#include "raven/core/view_angle_model.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

namespace raven {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

double LinearDeg(const LinearAngleModel& m, double pixel) {
  return m.slope_deg_per_px * pixel + m.intercept_deg;
}

double LinearInverse(const LinearAngleModel& m, double angle_rad) {
  return (angle_rad / kDegToRad - m.intercept_deg) / m.slope_deg_per_px;
}

}  // namespace

Eigen::Vector2d NormalisedPixel(const Rig& rig, double u, double v) {
  return {(u - 0.5 * (rig.image_width - 1)) / (0.5 * rig.image_width),
          (v - 0.5 * (rig.image_height - 1)) / (0.5 * rig.image_height)};
}

double EvaluatePolynomial(const cv::Mat& coefficients, double un, double vn) {
  // Horner in un over rows, each row a Horner polynomial in vn.
  double sum = 0.0;
  for (int i = coefficients.rows - 1; i >= 0; --i) {
    const double* row = coefficients.ptr<double>(i);
    double in_v = 0.0;
    for (int j = coefficients.cols - 1; j >= 0; --j) in_v = in_v * vn + row[j];
    sum = sum * un + in_v;
  }
  return sum;
}

const RangeBandModel* SelectRangeBand(const std::vector<RangeBandModel>& bands,
                                      double disparity_px) {
  if (bands.empty()) return nullptr;
  const RangeBandModel* best = &bands.front();
  double best_distance = std::numeric_limits<double>::infinity();
  for (const RangeBandModel& band : bands) {
    if (disparity_px >= band.min_disparity_px && disparity_px < band.max_disparity_px) return &band;
    const double distance = disparity_px < band.min_disparity_px
                                ? band.min_disparity_px - disparity_px
                                : disparity_px - band.max_disparity_px;
    if (distance < best_distance) {
      best_distance = distance;
      best = &band;
    }
  }
  return best;
}

ViewAngleModel::ViewAngleModel(const Rig& rig) : rig_(rig) {
  if (const std::string error = rig.Check(); !error.empty()) {
    throw std::invalid_argument("rig: " + error);
  }
  tan_half_hfov_ = std::tan(0.5 * rig.hfov_deg * kDegToRad);
  tan_half_vfov_ = std::tan(0.5 * rig.vfov_deg * kDegToRad);
}

double ViewAngleModel::AlphaFromColumn(double u) const {
  if (rig_.alpha_model) {
    return (rig_.alpha_model->slope_deg_per_px * u + rig_.alpha_model->intercept_deg) * kDegToRad;
  }
  const double k = u + 0.5;  // eq. 3-2: k indexes the pixel's left edge; we take its centre
  const double n = rig_.image_width;
  return std::atan((2.0 * k / n - 1.0) * tan_half_hfov_);  // eq. 3-7
}

double ViewAngleModel::ColumnFromAlpha(double alpha) const {
  if (rig_.alpha_model) {
    return (alpha / kDegToRad - rig_.alpha_model->intercept_deg) /
           rig_.alpha_model->slope_deg_per_px;
  }
  const double n = rig_.image_width;
  const double k = 0.5 * n * (std::tan(alpha) / tan_half_hfov_ + 1.0);  // eq. 3-7 inverted
  return k - 0.5;
}

double ViewAngleModel::BetaMax(double alpha) const {
  return 2.0 * std::atan(tan_half_vfov_ * std::cos(alpha));  // eq. 3-11
}

double ViewAngleModel::BetaFromRow(double v, double alpha) const {
  if (rig_.beta_model) {
    return (rig_.beta_model->slope_deg_per_px * v + rig_.beta_model->intercept_deg) * kDegToRad;
  }
  const double j = v + 0.5;
  const double m = rig_.image_height;
  return std::atan((1.0 - 2.0 * j / m) * tan_half_vfov_ * std::cos(alpha));  // eq. 3-12 (see header)
}

double ViewAngleModel::RowFromBeta(double beta, double alpha) const {
  if (rig_.beta_model) {
    return (beta / kDegToRad - rig_.beta_model->intercept_deg) / rig_.beta_model->slope_deg_per_px;
  }
  const double m = rig_.image_height;
  const double j = 0.5 * m * (1.0 - std::tan(beta) / (tan_half_vfov_ * std::cos(alpha)));
  return j - 0.5;
}

double ViewAngleModel::BetaFromRowAsPrinted(double v, double alpha) const {
  const double j = v + 0.5;
  const double m = rig_.image_height;
  return std::atan((0.5 - j / m) * tan_half_vfov_ * std::cos(alpha));  // eq. 3-12 as printed
}

double ViewAngleModel::AlphaNoBand(double u, double v) const {
  if (rig_.alpha_poly) {
    const Eigen::Vector2d n = NormalisedPixel(rig_, u, v);
    return EvaluatePolynomial(rig_.alpha_poly->coefficients, n.x(), n.y()) * kDegToRad;
  }
  return AlphaFromColumn(u);
}

double ViewAngleModel::BetaNoBand(double u, double v) const {
  if (rig_.beta_poly) {
    const Eigen::Vector2d n = NormalisedPixel(rig_, u, v);
    return EvaluatePolynomial(rig_.beta_poly->coefficients, n.x(), n.y()) * kDegToRad;
  }
  return BetaFromRow(v, AlphaNoBand(u, v));
}

double ViewAngleModel::AlphaAt(double u, double v, double disparity_px) const {
  if (const RangeBandModel* band = SelectRangeBand(rig_.range_models, disparity_px))
    return LinearDeg(band->alpha, u) * kDegToRad;
  return AlphaNoBand(u, v);
}

double ViewAngleModel::BetaAt(double u, double v, double disparity_px) const {
  if (const RangeBandModel* band = SelectRangeBand(rig_.range_models, disparity_px))
    return LinearDeg(band->beta, v) * kDegToRad;
  return BetaNoBand(u, v);
}

std::optional<Eigen::Vector2d> ViewAngleModel::PixelAt(double alpha, double beta,
                                                       double disparity_px) const {
  if (const RangeBandModel* band = SelectRangeBand(rig_.range_models, disparity_px))
    return Eigen::Vector2d(LinearInverse(band->alpha, alpha), LinearInverse(band->beta, beta));
  if (!rig_.alpha_poly && !rig_.beta_poly)
    return Eigen::Vector2d(ColumnFromAlpha(alpha), RowFromBeta(beta, alpha));
  // Newton's method on (AlphaNoBand, BetaNoBand) - (alpha, beta), started at
  // the ideal model's pixel: the corrective models stay within a few pixels
  // of it, where the polynomials are smooth and monotonic (Rig::Check).
  const double w = rig_.image_width, h = rig_.image_height;
  Eigen::Vector2d p(0.5 * w * (std::tan(alpha) / tan_half_hfov_ + 1.0) - 0.5,
                    0.5 * h * (1.0 - std::tan(beta) / (tan_half_vfov_ * std::cos(alpha))) - 0.5);
  constexpr double kStep = 1e-3;  // central differences, pixels: polynomials need no finer
  for (int iteration = 0; iteration < 50; ++iteration) {
    if (!p.allFinite() || std::abs(p.x() - 0.5 * w) > 1.5 * w || std::abs(p.y() - 0.5 * h) > 1.5 * h)
      return std::nullopt;
    const Eigen::Vector2d f(AlphaNoBand(p.x(), p.y()) - alpha, BetaNoBand(p.x(), p.y()) - beta);
    Eigen::Matrix2d j;
    j << AlphaNoBand(p.x() + kStep, p.y()) - AlphaNoBand(p.x() - kStep, p.y()),
        AlphaNoBand(p.x(), p.y() + kStep) - AlphaNoBand(p.x(), p.y() - kStep),
        BetaNoBand(p.x() + kStep, p.y()) - BetaNoBand(p.x() - kStep, p.y()),
        BetaNoBand(p.x(), p.y() + kStep) - BetaNoBand(p.x(), p.y() - kStep);
    j /= 2.0 * kStep;
    if (!(std::abs(j.determinant()) > 0.0)) return std::nullopt;
    Eigen::Vector2d step = j.inverse() * f;
    // Damp very long steps so one bad Jacobian cannot throw the iterate away.
    const double limit = 0.25 * std::max(w, h);
    if (step.norm() > limit) step *= limit / step.norm();
    p -= step;
    if (step.norm() < 1e-10) return p;
  }
  return std::nullopt;
}

Triangulation ViewAngleModel::Triangulate(double alpha1, double alpha2, double beta1) const {
  return TriangulateTangents(std::tan(alpha1), std::tan(alpha2), std::tan(beta1) / std::cos(alpha1));
}

Triangulation ViewAngleModel::TriangulateTangents(double t1, double t2, double tan_beta1_over_cos_alpha1) const {
  Triangulation result;
  const double denominator = t2 - t1;  // cot(a1) - cot(a2), times t1 t2
  // The left camera sees a point further right (perspective constraint):
  // t2 > t1 for every point in front of the rig. Equal tangents are parallel
  // rays (a point at infinity); a smaller t2 means the rays cross behind.
  if (denominator == 0.0 || !std::isfinite(denominator)) {
    result.status = TriangulationStatus::kParallelRays;
    return result;
  }
  if (denominator < 0.0) {
    result.status = TriangulationStatus::kBehindRig;
    return result;
  }
  const double s = rig_.baseline_m;
  const double z = s / denominator;                                // eq. 3-19, z
  const double x = s * t1 / denominator;                           // eq. 3-19, x
  const double y = tan_beta1_over_cos_alpha1 * z;                  // eq. 3-19, y = tan(b1) d_xz
  result.point_m = Eigen::Vector3d(x, y, z);
  return result;
}

Triangulation ViewAngleModel::TriangulatePixel(double u_right, double v_right,
                                               double disparity_px) const {
  if (disparity_px == 0.0) return Triangulation{TriangulationStatus::kParallelRays, {}};
  if (disparity_px < 0.0) return Triangulation{TriangulationStatus::kBehindRig, {}};
  if (!rig_.alpha_model && !rig_.beta_model && !rig_.alpha_poly && !rig_.beta_poly &&
      SelectRangeBand(rig_.range_models, disparity_px) == nullptr) {
    // The thesis's model without calibrated corrections: eq. 3-19 reads
    // tan(alpha) and tan(beta) / cos(alpha), which eqs. 3-7 and 3-12 give
    // without a trigonometric call (tan(atan(q)) = q, and eq. 3-12's cos(alpha)
    // cancels): the same point to rounding, at a sixth of the cost (depth
    // mapping triangulates six points a window).
    const double n = rig_.image_width, m = rig_.image_height;
    const double t1 = (2.0 * (u_right + 0.5) / n - 1.0) * tan_half_hfov_;                  // eq. 3-7
    const double t2 = (2.0 * (u_right + disparity_px + 0.5) / n - 1.0) * tan_half_hfov_;
    const double tan_beta_over_cos = (1.0 - 2.0 * (v_right + 0.5) / m) * tan_half_vfov_;  // eq. 3-12
    return TriangulateTangents(t1, t2, tan_beta_over_cos);
  }
  const double alpha1 = AlphaAt(u_right, v_right, disparity_px);
  const double beta1 = BetaAt(u_right, v_right, disparity_px);
  const double u_left = u_right + disparity_px;
  // Eq. 3-19's right-camera terms, which the row search below leaves as
  // they are.
  const double t1 = std::tan(alpha1);
  const double tan_beta1_over_cos = std::tan(beta1) / std::cos(alpha1);
  Triangulation t =
      TriangulateTangents(t1, std::tan(AlphaAt(u_left, v_right, disparity_px)), tan_beta1_over_cos);
  if (!rig_.alpha_poly || !rig_.range_models.empty() || t.status != TriangulationStatus::kOk)
    return t;
  // A polynomial alpha depends on the row too, and the left camera sees an
  // off-axis point at another row than the right one (it lies at another
  // alpha, so at another beta: beta2 = atan(y / d_xz2)); evaluate alpha2 at
  // the row where the point actually is in the left image. The coupling is
  // weak (a fraction of a pixel of row for a few thousandths of a degree of
  // alpha), so a few fixed-point steps converge far below pixel noise.
  // The slope of beta along the left column is taken once, at the right
  // image's row: over the fraction of a pixel the row moves, a smooth,
  // monotonic polynomial (Rig::Check) changes it by parts in a thousand,
  // which is all the steps lose in convergence.
  double v_left = v_right;
  constexpr double kStep = 1e-3;
  const double slope =
      (BetaNoBand(u_left, v_left + kStep) - BetaNoBand(u_left, v_left - kStep)) / (2.0 * kStep);
  if (!(std::abs(slope) > 0.0)) return t;
  for (int iteration = 0; iteration < 4; ++iteration) {
    const Eigen::Vector3d& p = t.point_m;
    const double beta2 = std::atan2(p.y(), std::hypot(p.x() + rig_.baseline_m, p.z()));
    // One step on the row: BetaNoBand(u_left, v) = beta2.
    const double step = (BetaNoBand(u_left, v_left) - beta2) / slope;
    v_left -= step;
    const Triangulation next =
        TriangulateTangents(t1, std::tan(AlphaNoBand(u_left, v_left)), tan_beta1_over_cos);
    if (next.status != TriangulationStatus::kOk) break;
    t = next;
    if (std::abs(step) < 1e-7) break;  // pixels: far below any disparity's noise
  }
  return t;
}

std::optional<Eigen::Vector3d> ViewAngleModel::RightRay(double u_right, double v_right,
                                                        double disparity_px) const {
  if (!rig_.alpha_model && !rig_.beta_model && !rig_.alpha_poly && !rig_.beta_poly &&
      SelectRangeBand(rig_.range_models, disparity_px) == nullptr) {
    // TriangulatePixel's tangents without corrections (eqs. 3-7, 3-12).
    const double n = rig_.image_width, m = rig_.image_height;
    return Eigen::Vector3d((2.0 * (u_right + 0.5) / n - 1.0) * tan_half_hfov_,
                           (1.0 - 2.0 * (v_right + 0.5) / m) * tan_half_vfov_, 1.0);
  }
  const double alpha1 = AlphaAt(u_right, v_right, disparity_px);
  if (!(std::abs(alpha1) < 0.5 * std::numbers::pi)) return std::nullopt;
  const double beta1 = BetaAt(u_right, v_right, disparity_px);
  return Eigen::Vector3d(std::tan(alpha1), std::tan(beta1) / std::cos(alpha1), 1.0);
}

std::optional<StereoProjection> ViewAngleModel::ProjectWithBand(const Eigen::Vector3d& point_m,
                                                                double band_disparity_px) const {
  const double x = point_m.x(), y = point_m.y(), z = point_m.z();
  const double s = rig_.baseline_m;
  // Right camera at the origin, left camera at x = -s (eq. 3-14).
  const double alpha1 = std::atan2(x, z);
  const double alpha2 = std::atan2(x + s, z);
  const double beta1 = std::atan2(y, std::hypot(x, z));
  const double beta2 = std::atan2(y, std::hypot(x + s, z));
  const auto right = PixelAt(alpha1, beta1, band_disparity_px);
  const auto left = PixelAt(alpha2, beta2, band_disparity_px);
  if (!right || !left) return std::nullopt;
  StereoProjection p;
  p.u_right = right->x();
  p.v_right = right->y();
  p.u_left = left->x();
  p.v_left = left->y();
  return p;
}

std::optional<StereoProjection> ViewAngleModel::Project(const Eigen::Vector3d& point_m) const {
  const double x = point_m.x(), y = point_m.y(), z = point_m.z();
  if (!(z > 0.0) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return std::nullopt;
  if (rig_.range_models.empty()) return ProjectWithBand(point_m, 0.0);
  // The band depends on the disparity, which depends on the band: take the
  // band whose own projection falls inside it, as TriangulatePixel would
  // select it.
  std::optional<StereoProjection> fallback;
  double fallback_distance = std::numeric_limits<double>::infinity();
  for (const RangeBandModel& band : rig_.range_models) {
    const auto p = ProjectWithBand(point_m, band.min_disparity_px);
    if (!p) continue;
    const double d = p->disparity_px();
    if (SelectRangeBand(rig_.range_models, d) == &band) return p;
    const double distance =
        d < band.min_disparity_px ? band.min_disparity_px - d : d - band.max_disparity_px;
    if (distance < fallback_distance) {
      fallback_distance = distance;
      fallback = ProjectWithBand(point_m, d);
    }
  }
  return fallback;
}

}  // namespace raven
