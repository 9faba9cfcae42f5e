#include "raven/sim/optics.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace raven::sim {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

std::string Describe(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

double Radial(const CameraIntrinsics& k, double r2) {
  return 1.0 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
}

double RadialLens(const LensOptions& lens, double r2) {
  return 1.0 + r2 * (lens.k1 + r2 * (lens.k2 + r2 * lens.k3));
}

// d(r * radial(r^2)) / dr: positive means the radial map is monotonic.
double RadialSlope(const LensOptions& lens, double r) {
  const double r2 = r * r;
  return 1.0 + r2 * (3.0 * lens.k1 + r2 * (5.0 * lens.k2 + r2 * 7.0 * lens.k3));
}

}  // namespace

std::string LensOptions::Check() const {
  if (!(hfov_deg > 1.0 && hfov_deg < 170.0))
    return "hfov_deg must be in (1, 170) degrees, got " + Describe(hfov_deg);
  if (!(vfov_deg > 1.0 && vfov_deg < 170.0))
    return "vfov_deg must be in (1, 170) degrees, got " + Describe(vfov_deg);
  for (const auto& [name, v] : {std::pair{"k1", k1}, std::pair{"k2", k2}, std::pair{"k3", k3},
                                std::pair{"p1", p1}, std::pair{"p2", p2}})
    if (!std::isfinite(v) || std::abs(v) > 10.0)
      return std::string(name) + " must be finite and within [-10, 10], got " + Describe(v);
  return {};
}

cv::Matx33d CameraIntrinsics::CameraMatrix() const {
  return cv::Matx33d(fx, 0, cx, 0, fy, cy, 0, 0, 1);
}

cv::Mat CameraIntrinsics::DistortionCoeffs() const {
  return (cv::Mat_<double>(1, 5) << k1, k2, p1, p2, k3);
}

CameraIntrinsics IntrinsicsFromLens(int width, int height, const LensOptions& lens) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("image size must be positive, got " + std::to_string(width) + "x" +
                                std::to_string(height));
  if (const std::string e = lens.Check(); !e.empty()) throw std::invalid_argument(e);
  const double x_edge = std::tan(0.5 * lens.hfov_deg * kDegToRad);
  const double y_edge = std::tan(0.5 * lens.vfov_deg * kDegToRad);
  // The distorted normalised coordinate of the outer pixel edge is
  // (W/2)/fx (cx = (W-1)/2, u = -0.5), so fx follows in closed form.
  const double xd_edge = x_edge * RadialLens(lens, x_edge * x_edge);
  const double yd_edge = y_edge * RadialLens(lens, y_edge * y_edge);
  if (!(xd_edge > 0) || !(yd_edge > 0))
    throw std::invalid_argument("lens distortion folds the image edge back (k1=" +
                                Describe(lens.k1) + ", k2=" + Describe(lens.k2) + ")");
  // Monotonic out to beyond the image corner, with margin for
  // misalignment: otherwise two rays would land on one pixel.
  const double r_corner = 1.25 * std::hypot(x_edge, y_edge);
  for (int i = 1; i <= 200; ++i) {
    const double r = r_corner * i / 200.0;
    if (RadialSlope(lens, r) <= 0.05)
      throw std::invalid_argument("lens distortion is not monotonic inside the image (k1=" +
                                  Describe(lens.k1) + ", k2=" + Describe(lens.k2) +
                                  ", k3=" + Describe(lens.k3) + ")");
  }
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = 0.5 * width / xd_edge;
  k.fy = 0.5 * height / yd_edge;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  k.k1 = lens.k1;
  k.k2 = lens.k2;
  k.k3 = lens.k3;
  k.p1 = lens.p1;
  k.p2 = lens.p2;
  return k;
}

cv::Point2d DistortAndProject(const CameraIntrinsics& k, cv::Point2d n) {
  const double x = n.x, y = n.y;
  const double r2 = x * x + y * y;
  const double radial = Radial(k, r2);
  const double xd = x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y;
  return {k.fx * xd + k.cx, k.fy * yd + k.cy};
}

std::optional<cv::Point2d> UnprojectPixel(const CameraIntrinsics& k, cv::Point2d pixel) {
  const double xd = (pixel.x - k.cx) / k.fx;
  const double yd = (pixel.y - k.cy) / k.fy;
  // Start from the radial-only fixed point, then Newton on the full model.
  double x = xd, y = yd;
  for (int i = 0; i < 3; ++i) {
    const double radial = Radial(k, x * x + y * y);
    x = xd / radial;
    y = yd / radial;
  }
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double r2 = x * x + y * y;
    const double radial = Radial(k, r2);
    const double dradial = k.k1 + r2 * (2.0 * k.k2 + r2 * 3.0 * k.k3);  // d radial / d r2
    const double fxv = x * radial + 2.0 * k.p1 * x * y + k.p2 * (r2 + 2.0 * x * x) - xd;
    const double fyv = y * radial + k.p1 * (r2 + 2.0 * y * y) + 2.0 * k.p2 * x * y - yd;
    const double j11 = radial + 2.0 * x * x * dradial + 2.0 * k.p1 * y + 6.0 * k.p2 * x;
    const double j12 = 2.0 * x * y * dradial + 2.0 * k.p1 * x + 2.0 * k.p2 * y;
    const double j21 = j12;
    const double j22 = radial + 2.0 * y * y * dradial + 6.0 * k.p1 * y + 2.0 * k.p2 * x;
    const double det = j11 * j22 - j12 * j21;
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    const double dx = (fxv * j22 - fyv * j12) / det;
    const double dy = (fyv * j11 - fxv * j21) / det;
    x -= dx;
    y -= dy;
    if (std::abs(dx) + std::abs(dy) < 1e-15) break;
  }
  // Accept only a true inverse: the forward model must land on the pixel.
  const cv::Point2d back = DistortAndProject(k, {x, y});
  if (!(std::abs(back.x - pixel.x) < 1e-8 && std::abs(back.y - pixel.y) < 1e-8))
    return std::nullopt;
  return cv::Point2d(x, y);
}

double HorizontalFovDeg(const CameraIntrinsics& k) {
  const auto a = UnprojectPixel(k, {-0.5, k.cy});
  const auto b = UnprojectPixel(k, {k.width - 0.5, k.cy});
  if (!a || !b) return 0.0;
  return (std::atan(b->x) - std::atan(a->x)) / kDegToRad;
}

double VerticalFovDeg(const CameraIntrinsics& k) {
  const auto a = UnprojectPixel(k, {k.cx, -0.5});
  const auto b = UnprojectPixel(k, {k.cx, k.height - 0.5});
  if (!a || !b) return 0.0;
  return (std::atan(b->y) - std::atan(a->y)) / kDegToRad;
}

std::string Misalignment::Check() const {
  if (!std::isfinite(shift_px) || std::abs(shift_px) > 1000.0)
    return "shift_px must be finite and within [-1000, 1000] pixels, got " + Describe(shift_px);
  if (!std::isfinite(roll_deg) || std::abs(roll_deg) > 45.0)
    return "roll_deg must be within [-45, 45] degrees, got " + Describe(roll_deg);
  if (!std::isfinite(yaw_deg) || std::abs(yaw_deg) > 10.0)
    return "yaw_deg must be within [-10, 10] degrees, got " + Describe(yaw_deg);
  return {};
}

cv::Point2d ApplyMisalignment(const Misalignment& m, int width, int height, cv::Point2d ideal) {
  const double cxc = 0.5 * (width - 1), cyc = 0.5 * (height - 1);
  const double c = std::cos(m.roll_deg * kDegToRad), s = std::sin(m.roll_deg * kDegToRad);
  const double du = ideal.x - cxc, dv = ideal.y - cyc;
  // Rotation from +u towards +v (rows grow downward), so a positive roll
  // makes the matching row grow with the column: r + tan(roll)(c - cx).
  return {cxc + c * du - s * dv, cyc + s * du + c * dv + m.shift_px};
}

cv::Point2d RemoveMisalignment(const Misalignment& m, int width, int height, cv::Point2d sensor) {
  const double cxc = 0.5 * (width - 1), cyc = 0.5 * (height - 1);
  const double c = std::cos(m.roll_deg * kDegToRad), s = std::sin(m.roll_deg * kDegToRad);
  const double du = sensor.x - cxc, dv = sensor.y - cyc - m.shift_px;
  return {cxc + c * du + s * dv, cyc - s * du + c * dv};
}

SimCamera::SimCamera(const CameraIntrinsics& intrinsics, const Misalignment& misalignment,
                     const cv::Point3d& centre_in_rig_m)
    : intrinsics_(intrinsics), misalignment_(misalignment), centre_(centre_in_rig_m) {}

std::optional<cv::Point2d> SimCamera::Project(const cv::Point3d& p) const {
  double x = p.x - centre_.x, z = p.z - centre_.z;
  if (misalignment_.yaw_deg != 0.0) {
    // Into the turned camera's axes: its z axis is the rig's z turned by
    // yaw towards +x.
    const double c = std::cos(misalignment_.yaw_deg * kDegToRad),
                 s = std::sin(misalignment_.yaw_deg * kDegToRad);
    const double xc = c * x - s * z, zc = s * x + c * z;
    x = xc;
    z = zc;
  }
  if (!(z > 1e-9)) return std::nullopt;
  // Rig y is up, camera y is down.
  const cv::Point2d n(x / z, -(p.y - centre_.y) / z);
  const cv::Point2d ideal = DistortAndProject(intrinsics_, n);
  if (misalignment_.shift_px == 0.0 && misalignment_.roll_deg == 0.0) return ideal;
  return ApplyMisalignment(misalignment_, intrinsics_.width, intrinsics_.height, ideal);
}

std::optional<cv::Point2d> SimCamera::RayAt(cv::Point2d pixel) const {
  cv::Point2d ideal = pixel;
  if (misalignment_.shift_px != 0.0 || misalignment_.roll_deg != 0.0)
    ideal = RemoveMisalignment(misalignment_, intrinsics_.width, intrinsics_.height, pixel);
  const auto n = UnprojectPixel(intrinsics_, ideal);
  if (!n) return std::nullopt;
  if (misalignment_.yaw_deg != 0.0) {
    // Back to rig axes: direction (n.x, -n.y, 1) turned by yaw.
    const double c = std::cos(misalignment_.yaw_deg * kDegToRad),
                 s = std::sin(misalignment_.yaw_deg * kDegToRad);
    const double xr = c * n->x + s, zr = -s * n->x + c;
    return cv::Point2d(xr / zr, -n->y / zr);
  }
  return cv::Point2d(n->x, -n->y);
}

}  // namespace raven::sim
