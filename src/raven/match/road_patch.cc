#include "raven/match/road_patch.h"

#include <algorithm>
#include <cmath>

namespace raven {

std::string RoadPatchOptions::Check() const {
  if (!(fraction >= 0) || !std::isfinite(fraction)) return "fraction: must be finite and >= 0 (0: off)";
  if (min_height_px < 2) return "min_height_px: must be >= 2";
  if (search_px < 1) return "search_px: must be >= 1";
  return {};
}

bool IsRoadPatch(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window, double disparity_px,
                 double baseline_m, std::optional<double> camera_height_m, const RoadPatchOptions& options,
                 const CorrespondenceOptions& correspondence, CorrespondenceWorkspace& workspace,
                 const cv::Matx23d* left_from_aligned) {
  if (!(options.fraction > 0) || !camera_height_m || !(*camera_height_m > 0) || !(baseline_m > 0) ||
      window.height < options.min_height_px || !std::isfinite(disparity_px))
    return false;
  const int half = window.height / 2;
  const cv::Rect upper_rect(window.x, window.y, window.width, half);
  const cv::Rect lower_rect(window.x, window.y + window.height - half, window.width, half);
  const WindowCorrespondence upper = CorrespondNear(left, right, upper_rect, disparity_px, options.search_px,
                                                    correspondence, workspace, left_from_aligned);
  if (upper.status != CorrespondenceStatus::kAccepted) return false;
  const WindowCorrespondence lower = CorrespondNear(left, right, lower_rect, disparity_px, options.search_px,
                                                    correspondence, workspace, left_from_aligned);
  if (lower.status != CorrespondenceStatus::kAccepted) return false;
  // The flat road's step between the halves' centres, `half` rows apart.
  const double road_step = baseline_m * half / *camera_height_m;
  return lower.disparity_px - upper.disparity_px > options.fraction * road_step;
}

}  // namespace raven
