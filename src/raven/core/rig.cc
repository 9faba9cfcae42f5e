#include "raven/core/rig.h"

#include <cmath>
#include <sstream>

namespace raven {
namespace {

std::string Describe(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Checks a CV_64F-convertible matrix of the given shape with finite entries.
std::string CheckMatrix(const cv::Mat& m, const char* name, int rows, int cols_or_zero) {
  if (m.empty()) return std::string(name) + ": missing";
  if (m.channels() != 1) return std::string(name) + ": expected a single-channel matrix";
  cv::Mat d;
  m.convertTo(d, CV_64F);
  if (cols_or_zero > 0) {
    if (d.rows != rows || d.cols != cols_or_zero)
      return std::string(name) + ": expected " + std::to_string(rows) + "x" +
             std::to_string(cols_or_zero) + ", got " + std::to_string(d.rows) + "x" +
             std::to_string(d.cols);
  } else {
    // Distortion vectors: 4, 5, 8, 12 or 14 coefficients, as a row or a column.
    const int n = static_cast<int>(d.total());
    if ((d.rows != 1 && d.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14))
      return std::string(name) + ": expected 4, 5, 8, 12 or 14 distortion coefficients, got " +
             std::to_string(d.rows) + "x" + std::to_string(d.cols);
  }
  for (int r = 0; r < d.rows; ++r)
    for (int c = 0; c < d.cols; ++c)
      if (!std::isfinite(d.at<double>(r, c))) return std::string(name) + ": not finite";
  return {};
}

std::string CheckCameraMatrix(const cv::Mat& m, const char* name) {
  std::string e = CheckMatrix(m, name, 3, 3);
  if (!e.empty()) return e;
  cv::Mat d;
  m.convertTo(d, CV_64F);
  if (!(d.at<double>(0, 0) > 0) || !(d.at<double>(1, 1) > 0))
    return std::string(name) + ": focal lengths must be > 0";
  if (d.at<double>(2, 0) != 0 || d.at<double>(2, 1) != 0 || d.at<double>(2, 2) != 1)
    return std::string(name) + ": last row must be [0, 0, 1]";
  return {};
}

// Checks that a polynomial angle model is usable and increases (alpha, with
// the column) or decreases (beta, with the row) over the image: a model
// that folds over would map two pixels to one ray.
std::string CheckPolynomial(const PolynomialAngleModel& p, const char* name, bool is_alpha,
                            int width, int height) {
  const cv::Mat& c = p.coefficients;
  if (c.empty()) return std::string(name) + ": empty matrix";
  if (c.channels() != 1 || c.type() != CV_64F)
    return std::string(name) + ": expected a real (CV_64F) matrix";
  if (c.rows > 8 || c.cols > 8)
    return std::string(name) + ": at most 8x8 coefficients (degree 7), got " +
           std::to_string(c.rows) + "x" + std::to_string(c.cols);
  for (int r = 0; r < c.rows; ++r)
    for (int k = 0; k < c.cols; ++k)
      if (!std::isfinite(c.at<double>(r, k))) return std::string(name) + ": not finite";
  // Sample the derivative along the model's own axis on a 9 x 9 grid.
  for (int gy = 0; gy <= 8; ++gy) {
    for (int gx = 0; gx <= 8; ++gx) {
      const double un = -1.0 + gx / 4.0, vn = -1.0 + gy / 4.0;
      double derivative = 0;
      for (int i = 0; i < c.rows; ++i) {
        for (int j = 0; j < c.cols; ++j) {
          const double coefficient = c.at<double>(i, j);
          if (is_alpha && i > 0) derivative += coefficient * i * std::pow(un, i - 1) * std::pow(vn, j);
          if (!is_alpha && j > 0) derivative += coefficient * j * std::pow(un, i) * std::pow(vn, j - 1);
        }
      }
      if (is_alpha ? !(derivative > 0) : !(derivative < 0))
        return std::string(name) + (is_alpha ? ": alpha must grow with the column" :
                                               ": beta must fall with the row (rows grow downward)") +
               " over the whole image (fails near pixel " +
               Describe(std::round((un * 0.5 * width + 0.5 * (width - 1)) * 10) / 10) + ", " +
               Describe(std::round((vn * 0.5 * height + 0.5 * (height - 1)) * 10) / 10) + ")";
    }
  }
  return {};
}

}  // namespace

std::string Rig::Check() const {
  // 1x1 is refused: no stereo geometry is defined on one pixel; 32768 bounds
  // what any later stage will allocate for one frame.
  if (image_width < 2 || image_width > 32768)
    return "image_width: must be in [2, 32768], got " + std::to_string(image_width);
  if (image_height < 2 || image_height > 32768)
    return "image_height: must be in [2, 32768], got " + std::to_string(image_height);
  if (!std::isfinite(baseline_m) || !(baseline_m > 0))
    return "baseline_m: must be a finite number > 0, got " + Describe(baseline_m);
  if (!std::isfinite(hfov_deg) || !(hfov_deg > 0) || !(hfov_deg < 180))
    return "hfov_deg: must be in (0, 180), got " + Describe(hfov_deg);
  if (!std::isfinite(vfov_deg) || !(vfov_deg > 0) || !(vfov_deg < 180))
    return "vfov_deg: must be in (0, 180), got " + Describe(vfov_deg);
  if (camera_height_m && (!std::isfinite(*camera_height_m) || *camera_height_m < 0))
    return "camera_height_m: must be a finite number >= 0, got " + Describe(*camera_height_m);
  for (auto [model, name] : {std::pair{&alpha_model, "alpha_model"}, std::pair{&beta_model, "beta_model"}}) {
    if (!*model) continue;
    const LinearAngleModel& m = **model;
    if (!std::isfinite(m.slope_deg_per_px) || !std::isfinite(m.intercept_deg))
      return std::string(name) + ": not finite";
    if (m.slope_deg_per_px == 0) return std::string(name) + ": slope must not be 0";
  }
  if (alpha_poly) {
    if (std::string e = CheckPolynomial(*alpha_poly, "alpha_poly", true, image_width, image_height);
        !e.empty())
      return e;
  }
  if (beta_poly) {
    if (std::string e = CheckPolynomial(*beta_poly, "beta_poly", false, image_width, image_height);
        !e.empty())
      return e;
  }
  for (size_t b = 0; b < range_models.size(); ++b) {
    const RangeBandModel& band = range_models[b];
    const std::string name = "range_models[" + std::to_string(b) + "]";
    const double values[] = {band.min_disparity_px, band.max_disparity_px,
                             band.alpha.slope_deg_per_px, band.alpha.intercept_deg,
                             band.beta.slope_deg_per_px, band.beta.intercept_deg};
    for (double v : values)
      if (!std::isfinite(v)) return name + ": not finite";
    if (!(band.min_disparity_px < band.max_disparity_px))
      return name + ": min_disparity_px must be < max_disparity_px, got " +
             Describe(band.min_disparity_px) + " and " + Describe(band.max_disparity_px);
    if (band.alpha.slope_deg_per_px == 0 || band.beta.slope_deg_per_px == 0)
      return name + ": slopes must not be 0";
    if (b > 0 && band.min_disparity_px < range_models[b - 1].max_disparity_px)
      return name + ": bands must be sorted by disparity and must not overlap";
  }
  if (calibration) {
    const OpenCvCalibration& c = *calibration;
    for (auto [m, name] : {std::pair{&c.M1, "M1"}, std::pair{&c.M2, "M2"}}) {
      std::string e = CheckCameraMatrix(*m, name);
      if (!e.empty()) return e;
    }
    for (auto [m, name] : {std::pair{&c.D1, "D1"}, std::pair{&c.D2, "D2"}}) {
      std::string e = CheckMatrix(*m, name, 0, 0);
      if (!e.empty()) return e;
    }
    if (std::string e = CheckMatrix(c.R, "R", 3, 3); !e.empty()) return e;
    // T as a column (stereoCalibrate) or a row; either way R and |T| are
    // still checked below.
    if (std::string e = CheckMatrix(c.T, "T", 3, 1); !e.empty()) {
      if (!CheckMatrix(c.T, "T", 1, 3).empty()) return e;
    }
    cv::Mat r;
    c.R.convertTo(r, CV_64F);
    const double orthonormality = cv::norm(r * r.t() - cv::Mat::eye(3, 3, CV_64F));
    if (orthonormality > 1e-6 || std::abs(cv::determinant(r) - 1.0) > 1e-6)
      return "R: not a rotation matrix (singular or not orthonormal)";
    cv::Mat t;
    c.T.convertTo(t, CV_64F);
    if (!(cv::norm(t) > 0)) return "T: zero baseline";
  }
  return {};
}

}  // namespace raven
