#include "raven/match/depth_edge.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace raven {

std::string DepthEdgeOptions::Check() const {
  if (min_width_px < 0) return "min_width_px: must be >= 0 (0: off)";
  if (!(tolerance_px > 0) || !std::isfinite(tolerance_px)) return "tolerance_px: must be finite and > 0";
  if (!(tolerance_rel >= 0) || !std::isfinite(tolerance_rel)) return "tolerance_rel: must be finite and >= 0";
  if (search_px < 1) return "search_px: must be >= 1";
  if (!(interior_cut > 0 && interior_cut < 0.5)) return "interior_cut: must be in (0, 0.5)";
  return {};
}

namespace {

// Two disparities are at different ranges when they differ by more than
// this (the halves' and the interior's test).
double Tolerance(const DepthEdgeOptions& options, double disparity_px) {
  return std::max(options.tolerance_px, options.tolerance_rel * std::abs(disparity_px));
}

// The parts are searched just beyond a step the tolerance would count:
// farther, a half of a uniform face finds rival matches (at hd, a sign's
// half 45 px off at 62 px searched +-44).
int SearchPx(const DepthEdgeOptions& options, double tolerance) {
  return static_cast<int>(std::ceil(tolerance)) + options.search_px;
}

bool Tested(const DepthEdgeOptions& options, const cv::Rect& window, double disparity_px) {
  return options.min_width_px > 0 && window.width >= std::max(2, options.min_width_px) &&
         std::isfinite(disparity_px);
}

}  // namespace

DepthEdgeSplit SplitAtDepthEdge(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                                double disparity_px, const DepthEdgeOptions& options,
                                const CorrespondenceOptions& correspondence,
                                CorrespondenceWorkspace& workspace,
                                const cv::Matx23d* left_from_aligned) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("DepthEdgeOptions: " + e);
  DepthEdgeSplit split;
  if (!Tested(options, window, disparity_px)) return split;
  const double tolerance = Tolerance(options, disparity_px);
  const int search = SearchPx(options, tolerance);
  const int half = window.width / 2;
  const cv::Rect left_half(window.x, window.y, half, window.height);
  const cv::Rect right_half(window.x + window.width - half, window.y, half, window.height);
  const WindowCorrespondence a = CorrespondNear(left, right, left_half, disparity_px, search,
                                                correspondence, workspace, left_from_aligned);
  if (!a.accepted()) return split;
  const WindowCorrespondence b = CorrespondNear(left, right, right_half, disparity_px, search,
                                                correspondence, workspace, left_from_aligned);
  if (!b.accepted()) return split;
  if (!(std::abs(a.disparity_px - b.disparity_px) > tolerance)) return split;
  // The window's match came from one half, which then has the window's
  // disparity; when neither has, both halves are mixtures (a triangle's
  // halves, each with background beside its slanted side) and the window
  // is kept.
  const bool first = std::abs(a.disparity_px - disparity_px) <= std::abs(b.disparity_px - disparity_px);
  if (!(std::abs((first ? a : b).disparity_px - disparity_px) <= options.tolerance_px)) return split;
  split.straddles = true;
  split.half = first ? left_half : right_half;
  split.disparity_px = first ? a.disparity_px : b.disparity_px;
  return split;
}

bool InteriorAgrees(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                    double disparity_px, const DepthEdgeOptions& options,
                    const CorrespondenceOptions& correspondence, CorrespondenceWorkspace& workspace,
                    const cv::Matx23d* left_from_aligned) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("DepthEdgeOptions: " + e);
  if (!options.interior_test || !Tested(options, window, disparity_px)) return true;
  const int cut = std::max(1, static_cast<int>(options.interior_cut * window.width));
  const cv::Rect interior(window.x + cut, window.y, window.width - 2 * cut, window.height);
  if (interior.width < 1) return true;
  const double tolerance = Tolerance(options, disparity_px);
  const WindowCorrespondence c = CorrespondNear(left, right, interior, disparity_px, SearchPx(options, tolerance),
                                                correspondence, workspace, left_from_aligned);
  return !c.accepted() || !(std::abs(c.disparity_px - disparity_px) > tolerance);
}

}  // namespace raven
