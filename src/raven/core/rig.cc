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
    if (std::string e = CheckMatrix(c.T, "T", 3, 1); !e.empty()) {
      if (CheckMatrix(c.T, "T", 1, 3).empty()) return {};
      return e;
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
