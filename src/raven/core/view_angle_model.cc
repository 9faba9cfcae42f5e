#include "raven/core/view_angle_model.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace raven {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

}  // namespace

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

Triangulation ViewAngleModel::Triangulate(double alpha1, double alpha2, double beta1) const {
  Triangulation result;
  const double t1 = std::tan(alpha1);
  const double t2 = std::tan(alpha2);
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
  const double y = std::tan(beta1) * z / std::cos(alpha1);         // eq. 3-19, y = tan(b1) d_xz
  result.point_m = Eigen::Vector3d(x, y, z);
  return result;
}

Triangulation ViewAngleModel::TriangulatePixel(double u_right, double v_right,
                                               double disparity_px) const {
  if (disparity_px == 0.0) return Triangulation{TriangulationStatus::kParallelRays, {}};
  if (disparity_px < 0.0) return Triangulation{TriangulationStatus::kBehindRig, {}};
  const double alpha1 = AlphaFromColumn(u_right);
  const double alpha2 = AlphaFromColumn(u_right + disparity_px);
  const double beta1 = BetaFromRow(v_right, alpha1);
  return Triangulate(alpha1, alpha2, beta1);
}

std::optional<StereoProjection> ViewAngleModel::Project(const Eigen::Vector3d& point_m) const {
  const double x = point_m.x(), y = point_m.y(), z = point_m.z();
  if (!(z > 0.0) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return std::nullopt;
  const double s = rig_.baseline_m;
  // Right camera at the origin, left camera at x = -s (eq. 3-14).
  const double alpha1 = std::atan2(x, z);
  const double alpha2 = std::atan2(x + s, z);
  const double beta1 = std::atan2(y, std::hypot(x, z));
  const double beta2 = std::atan2(y, std::hypot(x + s, z));
  StereoProjection p;
  p.u_right = ColumnFromAlpha(alpha1);
  p.v_right = RowFromBeta(beta1, alpha1);
  p.u_left = ColumnFromAlpha(alpha2);
  p.v_left = RowFromBeta(beta2, alpha2);
  return p;
}

}  // namespace raven
