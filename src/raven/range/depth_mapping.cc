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
  const Triangulation l = geometry.Triangulate(left_edge, v_centre, disparity_px);
  const Triangulation r = geometry.Triangulate(right_edge, v_centre, disparity_px);
  const Triangulation t = geometry.Triangulate(u_centre, top_edge, disparity_px);
  const Triangulation b = geometry.Triangulate(u_centre, bottom_edge, disparity_px);
  const auto& p = centre.point_m;
  // Scale each edge point to the centre's depth: a pixel's ray is fixed, so
  // at depth z its lateral offset scales as z / z_edge.
  auto at_depth = [&](const Triangulation& e) -> Eigen::Vector3d {
    return e.status == TriangulationStatus::kOk ? Eigen::Vector3d(e.point_m * (p.z() / e.point_m.z()))
                                                : p;
  };
  result.width_m = std::abs(at_depth(r).x() - at_depth(l).x());
  result.height_m = std::abs(at_depth(t).y() - at_depth(b).y());

  if (options.reject_road_surface && geometry.rig().camera_height_m) {
    const double ground_y = -*geometry.rig().camera_height_m;
    const double top_y = at_depth(t).y();
    if (top_y < ground_y + options.road_surface_max_height_m) {
      result.status = RangeStatus::kRoadSurface;
      return result;
    }
  }
  if (options.below_ground_px > 0 && geometry.rig().camera_height_m) {
    const Triangulation raised =
        geometry.Triangulate(u_centre, bottom_edge - options.below_ground_px, disparity_px);
    if (raised.status == TriangulationStatus::kOk && at_depth(raised).y() < -*geometry.rig().camera_height_m) {
      result.status = RangeStatus::kOutsideWorld;
      return result;
    }
  }
  if (p.z() < options.min_z_m || p.z() > options.max_z_m || std::abs(p.x()) > options.max_abs_x_m ||
      p.y() > options.max_y_m || disparity_px < options.min_disparity_px) {
    result.status = RangeStatus::kOutsideWorld;
  }
  return result;
}

}  // namespace raven
