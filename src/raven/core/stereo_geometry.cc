#include "raven/core/stereo_geometry.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace raven {
namespace {

cv::Mat AsDouble(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  return d;
}

void CheckPair(const Rig& rig, const cv::Mat& left, const cv::Mat& right) {
  if (left.size() != right.size() || left.type() != right.type())
    throw std::invalid_argument("Rectify: left and right images differ in size or type");
  if (left.cols != rig.image_width || left.rows != rig.image_height)
    throw std::invalid_argument("Rectify: image is " + std::to_string(left.cols) + "x" +
                                std::to_string(left.rows) + ", rig expects " +
                                std::to_string(rig.image_width) + "x" +
                                std::to_string(rig.image_height));
}

}  // namespace

ViewAngleStereo::ViewAngleStereo(const Rig& rig) : StereoGeometry(rig), model_(rig) {}

Triangulation ViewAngleStereo::Triangulate(double u_right, double v_right,
                                           double disparity_px) const {
  return model_.TriangulatePixel(u_right, v_right, disparity_px);
}

std::optional<Eigen::Vector3d> ViewAngleStereo::RightRay(double u_right, double v_right,
                                                         double disparity_px) const {
  return model_.RightRay(u_right, v_right, disparity_px);
}

std::optional<StereoProjection> ViewAngleStereo::Project(const Eigen::Vector3d& point_m) const {
  return model_.Project(point_m);
}

void ViewAngleStereo::Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw,
                              cv::Mat& left_out, cv::Mat& right_out) const {
  CheckPair(rig_, left_raw, right_raw);
  left_raw.copyTo(left_out);
  right_raw.copyTo(right_out);
}

std::string RectifiedStereoOptions::Check() const {
  if (!(rectify_alpha == -1.0 || (rectify_alpha >= 0.0 && rectify_alpha <= 1.0)))
    return "rectify_alpha: must be -1 (OpenCV's default) or in [0, 1]";
  return {};
}

RectifiedStereo::RectifiedStereo(const Rig& rig, const RectifiedStereoOptions& options)
    : StereoGeometry(rig) {
  if (const std::string e = rig.Check(); !e.empty()) throw std::invalid_argument("rig: " + e);
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument(e);
  if (!rig.calibration) throw std::invalid_argument("rig: no OpenCV calibration (M1..T)");
  const OpenCvCalibration& c = *rig.calibration;
  const cv::Mat M1 = AsDouble(c.M1), D1 = AsDouble(c.D1), M2 = AsDouble(c.M2), D2 = AsDouble(c.D2);
  const cv::Mat R = AsDouble(c.R);
  const cv::Mat T = AsDouble(c.T).reshape(1, 3);
  const cv::Size size(rig.image_width, rig.image_height);
  // Camera 1 = left, camera 2 = right (CONTRACT). CALIB_ZERO_DISPARITY puts
  // both principal points at the same column, so points at infinity have
  // zero disparity.
  cv::stereoRectify(M1, D1, M2, D2, size, R, T, R1_, R2_, P1_, P2_, Q_, cv::CALIB_ZERO_DISPARITY,
                    options.rectify_alpha, size);
  cv::initUndistortRectifyMap(M1, D1, R1_, P1_, size, CV_16SC2, left_map1_, left_map2_);
  cv::initUndistortRectifyMap(M2, D2, R2_, P2_, size, CV_16SC2, right_map1_, right_map2_);

  focal_px_ = P2_.at<double>(0, 0);
  cx_left_ = P1_.at<double>(0, 2);
  cx_right_ = P2_.at<double>(0, 2);
  cy_ = P2_.at<double>(1, 2);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) right_rect_from_right_(r, k) = R2_.at<double>(r, k);
  // Rectified frames share one orientation: p_rect2 = R2 (R p1 + T) =
  // p_rect1 + R2 T, so the left rectified frame is the right one shifted by -R2 T.
  const cv::Mat r2t = R2_ * T;
  left_rect_from_right_rect_ =
      -Eigen::Vector3d(r2t.at<double>(0), r2t.at<double>(1), r2t.at<double>(2));
  baseline_m_ = left_rect_from_right_rect_.x();  // = |T| for a horizontal rig
  if (!(focal_px_ > 0) || !(left_rect_from_right_rect_.x() > 0))
    throw std::invalid_argument(
        "rig: T must place the left camera (camera 1) to the left of the right camera "
        "(camera 2): expected T.x < 0");
}

Triangulation RectifiedStereo::Triangulate(double u_right, double v_right,
                                           double disparity_px) const {
  // In rectified pixels disparity = f s / z + (cx_left - cx_right).
  const double d = disparity_px - (cx_left_ - cx_right_);
  if (d == 0.0 || !std::isfinite(d)) return Triangulation{TriangulationStatus::kParallelRays, {}};
  if (d < 0.0) return Triangulation{TriangulationStatus::kBehindRig, {}};
  const double z = focal_px_ * baseline_m_ / d;
  const Eigen::Vector3d in_right_rect((u_right - cx_right_) * z / focal_px_,
                                      (v_right - cy_) * z / focal_px_, z);
  // Back to the physical right camera (OpenCV axes, y down), then to the
  // thesis frame (y up).
  const Eigen::Vector3d in_right = right_rect_from_right_.transpose() * in_right_rect;
  return Triangulation{TriangulationStatus::kOk,
                       Eigen::Vector3d(in_right.x(), -in_right.y(), in_right.z())};
}

std::optional<Eigen::Vector3d> RectifiedStereo::RightRay(double u_right, double v_right,
                                                         double /*disparity_px*/) const {
  // Triangulate's point at z = 1 in the rectified frame, taken back to the
  // physical right camera and the thesis frame as Triangulate does.
  const Eigen::Vector3d in_right =
      right_rect_from_right_.transpose() *
      Eigen::Vector3d((u_right - cx_right_) / focal_px_, (v_right - cy_) / focal_px_, 1.0);
  if (!(in_right.z() > 0.0) || !in_right.allFinite()) return std::nullopt;
  return Eigen::Vector3d(in_right.x(), -in_right.y(), in_right.z()) / in_right.z();
}

std::optional<StereoProjection> RectifiedStereo::Project(const Eigen::Vector3d& point_m) const {
  if (!point_m.allFinite()) return std::nullopt;
  const Eigen::Vector3d in_right(point_m.x(), -point_m.y(), point_m.z());
  const Eigen::Vector3d in_right_rect = right_rect_from_right_ * in_right;
  const Eigen::Vector3d in_left_rect = in_right_rect + left_rect_from_right_rect_;
  if (!(in_right_rect.z() > 0.0) || !(in_left_rect.z() > 0.0)) return std::nullopt;
  StereoProjection p;
  p.u_right = focal_px_ * in_right_rect.x() / in_right_rect.z() + cx_right_;
  p.v_right = focal_px_ * in_right_rect.y() / in_right_rect.z() + cy_;
  p.u_left = focal_px_ * in_left_rect.x() / in_left_rect.z() + cx_left_;
  p.v_left = focal_px_ * in_left_rect.y() / in_left_rect.z() + cy_;
  return p;
}

void RectifiedStereo::Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw,
                              cv::Mat& left_out, cv::Mat& right_out) const {
  CheckPair(rig_, left_raw, right_raw);
  cv::remap(left_raw, left_out, left_map1_, left_map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right_raw, right_out, right_map1_, right_map2_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

std::unique_ptr<StereoGeometry> MakeStereoGeometry(const Rig& rig) {
  if (rig.calibration) return std::make_unique<RectifiedStereo>(rig);
  return std::make_unique<ViewAngleStereo>(rig);
}

}  // namespace raven
