// The TRUE optics of the simulated cameras: OpenCV's pinhole + distortion
// model (k1, k2, p1, p2, k3), so that a later chessboard calibration
// (cv::stereoCalibrate) can recover exactly what was rendered, plus the
// left camera's sensor misalignment in the pixel convention of CONTRACT's
// `raven register`.
//
// Why this model: the thesis found that its cameras' real optics differed
// from the manufacturer's 57 x 41 degree pinhole (4.5): a fisheye (barrel)
// effect, most pronounced vertically, and an effective horizontal view
// angle of about 55 degrees (eq. 4-1). Radial distortion with k1 < 0 is the
// standard description of that barrel effect.
//
// Pixel convention: pixel (c, r) has its centre at (c, r) (OpenCV); a
// perfect camera has its principal point at ((W-1)/2, (H-1)/2). Camera
// axes are OpenCV's (x right, y DOWN, z forward); the rig frame (CONTRACT)
// has y UP, so a rig-frame ray (a, b, 1) is the normalised camera
// coordinate (a, -b).
#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

namespace raven::sim {

// A camera's true optics described the way people specify lenses.
struct LensOptions {
  // Full horizontal view angle between the outer edges of the centre row
  // (columns -0.5 and W-0.5), distortion included, degrees. 57: the
  // manufacturer's rating of the thesis cameras (1.7).
  double hfov_deg = 57.0;
  // Full vertical view angle between the outer edges of the centre column,
  // distortion included, degrees. 41: the thesis cameras' rating (1.7).
  double vfov_deg = 41.0;
  // OpenCV radial coefficients on normalised coordinates; 0 = pinhole.
  // k1 < 0 is barrel ("fisheye", thesis Figure 4.10) distortion.
  double k1 = 0.0;
  double k2 = 0.0;
  double k3 = 0.0;
  // OpenCV tangential (decentring) coefficients; 0 = a centred lens.
  double p1 = 0.0;
  double p2 = 0.0;

  // Empty when usable, else a message naming the field.
  std::string Check() const;
};

// OpenCV intrinsics of one camera.
struct CameraIntrinsics {
  int width = 160;   // pixels
  int height = 120;  // pixels
  double fx = 0, fy = 0;  // focal lengths, pixels (non-square pixels allowed)
  double cx = 0, cy = 0;  // principal point, pixels (pixel-centre convention)
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;  // OpenCV distortion

  cv::Matx33d CameraMatrix() const;
  // 1x5 CV_64F (k1, k2, p1, p2, k3), OpenCV's order.
  cv::Mat DistortionCoeffs() const;
};

// Intrinsics whose centre row and column span exactly the lens's view angles
// (radial terms only enter this definition; p1, p2 are applied as given).
// Throws std::invalid_argument when lens.Check() fails, when the size is not
// positive, or when the distortion is not monotonic over the image (then
// pixels would not map to unique rays).
CameraIntrinsics IntrinsicsFromLens(int width, int height, const LensOptions& lens);

// Forward model: normalised undistorted camera coordinates (x/z, y/z,
// OpenCV axes) -> distorted pixel. Exactly cv::projectPoints' formula.
cv::Point2d DistortAndProject(const CameraIntrinsics& k, cv::Point2d normalised);

// Inverse model: pixel -> normalised undistorted coordinates by Newton's
// method on the full distortion model (converges to ~1e-15 in a few steps;
// cv::undistortPoints' fixed-point iteration stops at ~1e-3 px near the
// corners of strongly distorted lenses). Empty when it does not converge.
std::optional<cv::Point2d> UnprojectPixel(const CameraIntrinsics& k, cv::Point2d pixel);

// Full view angles of the centre row / column (outer pixel edges), degrees.
double HorizontalFovDeg(const CameraIntrinsics& k);
double VerticalFovDeg(const CameraIntrinsics& k);

// The left camera's sensor misalignment, defined in PIXEL space exactly as
// CONTRACT's `raven register` reports it: the left-image row that matches
// right-image row r at column c is r + shift_px + tan(roll) * (c - (W-1)/2).
// It is rendered as an in-plane rotation of the sensor by roll about the
// image centre plus a vertical offset of shift_px; to first order that is
// the relation above (the rotation adds second-order terms, e.g. the row of
// a point 60 px above the centre moves by (1 - cos roll) * 60 = 0.0015 px at
// roll = 0.4 degrees). This is what registration preprocessing (thesis 3.4,
// 4.2) must estimate and remove.
struct Misalignment {
  double shift_px = 0.0;  // vertical offset of the left image, pixels (+ = content moves down)
  double roll_deg = 0.0;  // in-plane rotation, degrees (+ = rows descend to the right)
  // Rotation of the whole left camera about the rig's vertical axis,
  // degrees (+ = turned right, towards +x). Not a pixel-space effect: the
  // camera's rays turn, so every disparity shrinks by about f tan(yaw) (thesis
  // 4.2: the rotation its preprocessor cannot see, the one that biases range
  // most).
  double yaw_deg = 0.0;
  std::string Check() const;
};

// Ideal (aligned) left pixel -> pixel on the misaligned sensor, and back.
cv::Point2d ApplyMisalignment(const Misalignment& m, int width, int height, cv::Point2d ideal);
cv::Point2d RemoveMisalignment(const Misalignment& m, int width, int height, cv::Point2d sensor);

// One camera of the rig as rendered: intrinsics, optional misalignment, and
// its optical centre in the rig frame (right camera at the origin, left at
// x = -baseline_m). Its axes are parallel to the rig's (thesis 3.7: "cameras
// aimed parallel"); any residual misalignment is the pixel-space one above.
class SimCamera {
 public:
  SimCamera() = default;
  SimCamera(const CameraIntrinsics& intrinsics, const Misalignment& misalignment,
            const cv::Point3d& centre_in_rig_m);

  // Rig-frame point (x right, y up, z forward, metres) -> pixel on this
  // camera's sensor. Empty when the point is not in front (z <= 1e-9).
  std::optional<cv::Point2d> Project(const cv::Point3d& point_in_rig_m) const;

  // Pixel on the sensor -> ray direction in the rig frame, as (a, b) with
  // direction (a, b, 1): a = x/z, b = y/z (y up). Empty when the inverse
  // distortion does not converge.
  std::optional<cv::Point2d> RayAt(cv::Point2d pixel) const;

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const Misalignment& misalignment() const { return misalignment_; }
  const cv::Point3d& centre_in_rig_m() const { return centre_; }
  int width() const { return intrinsics_.width; }
  int height() const { return intrinsics_.height; }

 private:
  CameraIntrinsics intrinsics_;
  Misalignment misalignment_;
  cv::Point3d centre_;
};

}  // namespace raven::sim
