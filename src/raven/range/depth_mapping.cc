#include "raven/range/depth_mapping.h"

#include <cmath>
#include <stdexcept>

namespace raven {

std::string DepthMappingOptions::Check() const {
  if (!(road_surface_max_height_m >= 0)) return "road_surface_max_height_m: must be >= 0";
  if (!(below_ground_px >= 0) || !std::isfinite(below_ground_px))
    return "below_ground_px: must be finite and >= 0 (0: off)";
  if (!(min_z_m > 0)) return "min_z_m: must be > 0";
  if (!(max_z_m > min_z_m)) return "max_z_m: must be > min_z_m";
  if (!(max_abs_x_m > 0)) return "max_abs_x_m: must be > 0";
  if (!std::isfinite(max_y_m)) return "max_y_m: must be finite";
  if (!std::isfinite(max_height_m)) return "max_height_m: must be finite (<= 0: off)";
  if (!(min_disparity_px >= 0) || !std::isfinite(min_disparity_px)) return "min_disparity_px: must be >= 0";
  return {};
}

const char* RangeStatusName(RangeStatus status) {
  switch (status) {
    case RangeStatus::kOk: return "ok";
    case RangeStatus::kParallelRays: return "parallel_rays";
    case RangeStatus::kBehindRig: return "behind_rig";
    case RangeStatus::kRoadSurface: return "road_surface";
    case RangeStatus::kOutsideWorld: return "outside_world";
  }
  return "unknown";
}

MappedWindow MapWindow(const StereoGeometry& geometry, const cv::Rect2d& window,
                       double disparity_px, const DepthMappingOptions& options) {
  MappedWindow result;
  const double u_centre = window.x + 0.5 * (window.width - 1.0);
  const double v_centre = window.y + 0.5 * (window.height - 1.0);
  const Triangulation centre = geometry.Triangulate(u_centre, v_centre, disparity_px);
  if (centre.status == TriangulationStatus::kParallelRays) {
    result.status = RangeStatus::kParallelRays;
    return result;
  }
  if (centre.status == TriangulationStatus::kBehindRig) {
    result.status = RangeStatus::kBehindRig;
    return result;
  }
  result.position_m = centre.point_m;
  // The window's edges at the same disparity: the object is taken as a
  // rectangle facing the rig (1.4), all at the centre's range.
  const double left_edge = window.x - 0.5, right_edge = window.x + window.width - 0.5;
  const double top_edge = window.y - 0.5, bottom_edge = window.y + window.height - 0.5;
  const auto& p = centre.point_m;
  // Each edge at the centre's depth: the edge pixel's ray scaled to it (a
  // pixel's ray is fixed, so its point at any disparity is z times the ray;
  // the ray alone needs no row search in the left image). An edge whose ray
  // does not point forward stays at the centre.
  auto at_depth = [&](double u, double v) -> Eigen::Vector3d {
    const std::optional<Eigen::Vector3d> ray = geometry.RightRay(u, v, disparity_px);
    return ray ? Eigen::Vector3d(*ray * p.z()) : p;
  };
  const Eigen::Vector3d l = at_depth(left_edge, v_centre), r = at_depth(right_edge, v_centre);
  const Eigen::Vector3d t = at_depth(u_centre, top_edge), b = at_depth(u_centre, bottom_edge);
  result.width_m = std::abs(r.x() - l.x());
  result.height_m = std::abs(t.y() - b.y());

  if (options.reject_road_surface && geometry.rig().camera_height_m) {
    const double ground_y = -*geometry.rig().camera_height_m;
    const double top_y = t.y();
    if (top_y < ground_y + options.road_surface_max_height_m) {
      result.status = RangeStatus::kRoadSurface;
      return result;
    }
  }
  if (options.below_ground_px > 0 && geometry.rig().camera_height_m) {
    const std::optional<Eigen::Vector3d> raised =
        geometry.RightRay(u_centre, bottom_edge - options.below_ground_px, disparity_px);
    if (raised && raised->y() * p.z() < -*geometry.rig().camera_height_m) {
      result.status = RangeStatus::kOutsideWorld;
      return result;
    }
  }
  // Over the road: the bottom edge at the centre's depth (b, above) higher
  // than max_height_m above the ground.
  if (options.max_height_m > 0 && geometry.rig().camera_height_m &&
      b.y() > options.max_height_m - *geometry.rig().camera_height_m) {
    result.status = RangeStatus::kOutsideWorld;
    return result;
  }
  if (p.z() < options.min_z_m || p.z() > options.max_z_m || std::abs(p.x()) > options.max_abs_x_m ||
      p.y() > options.max_y_m ||
      (options.min_disparity_px > 0 && disparity_px <= options.min_disparity_px)) {
    result.status = RangeStatus::kOutsideWorld;
  }
  return result;
}

}  // namespace raven
