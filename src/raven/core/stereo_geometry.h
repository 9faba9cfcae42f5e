// Stereo geometry behind one interface: the thesis's view-angle model (3.7)
// or, when the rig holds an OpenCV calibration (M1..T), undistortion +
// rectification maps built once and triangulation in the rectified frame.
//
// Both give points in the thesis frame (Figure 1.1: origin at the right
// camera's optical centre, x right, y up, z forward, metres) and work in the
// pixels of the images the pipeline matches: raw images for the view-angle
// model, rectified images for the OpenCV path.
#pragma once

#include <memory>
#include <optional>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "raven/core/rig.h"
#include "raven/core/view_angle_model.h"

namespace raven {

class StereoGeometry {
 public:
  virtual ~StereoGeometry() = default;

  // A right-image pixel (u, v) whose left-image match is at column u + d.
  virtual Triangulation Triangulate(double u_right, double v_right, double disparity_px) const = 0;
  // The right camera's ray through (u, v), in the thesis frame, scaled to
  // z = 1: every point Triangulate(u, v, disparity_px) gives that succeeds is
  // its z times this ray (the origin is the right camera's centre). The
  // disparity only selects the model where the rig's depends on it (range
  // bands). Empty when the ray does not point forward.
  virtual std::optional<Eigen::Vector3d> RightRay(double u_right, double v_right,
                                                  double disparity_px) const = 0;

  // Projects a thesis-frame point into both matched images; empty when it is
  // not in front of both cameras.
  virtual std::optional<StereoProjection> Project(const Eigen::Vector3d& point_m) const = 0;

  // Whether raw camera images must go through Rectify() before matching.
  virtual bool NeedsRectification() const = 0;

  // Warps a raw pair into the matched images (CV_8UC3 or CV_8UC1, the rig's
  // size). The view-angle model copies. Outputs are reused when the sizes
  // already match (no per-frame allocation).
  virtual void Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat& left_out,
                       cv::Mat& right_out) const = 0;

  const Rig& rig() const { return rig_; }

 protected:
  explicit StereoGeometry(const Rig& rig) : rig_(rig) {}
  Rig rig_;
};

// The view-angle model of 3.7 (with the corrective models when present).
class ViewAngleStereo final : public StereoGeometry {
 public:
  explicit ViewAngleStereo(const Rig& rig);
  Triangulation Triangulate(double u_right, double v_right, double disparity_px) const override;
  std::optional<Eigen::Vector3d> RightRay(double u_right, double v_right,
                                          double disparity_px) const override;
  std::optional<StereoProjection> Project(const Eigen::Vector3d& point_m) const override;
  bool NeedsRectification() const override { return false; }
  void Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat& left_out,
               cv::Mat& right_out) const override;
  const ViewAngleModel& model() const { return model_; }

 private:
  ViewAngleModel model_;
};

struct RectifiedStereoOptions {
  // cv::stereoRectify's free scaling: 0 keeps only valid pixels (no black
  // borders, which would otherwise create false contrast features), 1 keeps
  // every source pixel.
  double rectify_alpha = 0.0;
  std::string Check() const;
};

// OpenCV path: cv::stereoRectify (CALIB_ZERO_DISPARITY) + initUndistortRectifyMap,
// built once in the constructor.
class RectifiedStereo final : public StereoGeometry {
 public:
  // Throws std::invalid_argument when the rig has no calibration or fails Check().
  explicit RectifiedStereo(const Rig& rig, const RectifiedStereoOptions& options = {});
  Triangulation Triangulate(double u_right, double v_right, double disparity_px) const override;
  std::optional<Eigen::Vector3d> RightRay(double u_right, double v_right,
                                          double disparity_px) const override;
  std::optional<StereoProjection> Project(const Eigen::Vector3d& point_m) const override;
  bool NeedsRectification() const override { return true; }
  void Rectify(const cv::Mat& left_raw, const cv::Mat& right_raw, cv::Mat& left_out,
               cv::Mat& right_out) const override;

  // Rectified focal length (px) and baseline (m): disparity = f * s / z.
  double focal_px() const { return focal_px_; }
  double baseline_m() const { return baseline_m_; }
  const cv::Mat& R1() const { return R1_; }
  const cv::Mat& R2() const { return R2_; }
  const cv::Mat& P1() const { return P1_; }
  const cv::Mat& P2() const { return P2_; }

 private:
  cv::Mat R1_, R2_, P1_, P2_, Q_;
  cv::Mat left_map1_, left_map2_, right_map1_, right_map2_;
  Eigen::Matrix3d right_rect_from_right_ = Eigen::Matrix3d::Identity();  // R2
  Eigen::Vector3d left_rect_from_right_rect_ = Eigen::Vector3d::Zero();  // -R2 T
  double focal_px_ = 0, cx_left_ = 0, cx_right_ = 0, cy_ = 0, baseline_m_ = 0;
};

// RectifiedStereo when rig.calibration is present, else ViewAngleStereo.
std::unique_ptr<StereoGeometry> MakeStereoGeometry(const Rig& rig);

}  // namespace raven
