#include "raven/match/left_right_check.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace raven {

std::string LeftRightCheckOptions::Check() const {
  if (!(tolerance_px > 0) || !std::isfinite(tolerance_px)) return "tolerance_px: must be finite and > 0";
  if (search_px < 1) return "search_px: must be >= 1";
  return {};
}

WindowCorrespondence CorrespondBack(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                                    double disparity_px, int search_px,
                                    const CorrespondenceOptions& correspondence,
                                    CorrespondenceWorkspace& workspace,
                                    const cv::Matx23d* left_from_aligned) {
  WindowCorrespondence result;  // kNoRoom
  if (!std::isfinite(disparity_px)) return result;
  const int d = static_cast<int>(std::lround(disparity_px));
  const cv::Rect left_window(window.x + d, window.y, window.width, window.height);
  if (left_window.x < 0 || left_window.x + left_window.width > left.cols) return result;
  // The right image's band reaches from the largest shift's column to the
  // smallest's: right column = left column - shift.
  const int max_shift = std::min(d + search_px, left_window.x);
  const int min_shift = std::max({0, d - search_px, correspondence.min_disparity_px});
  if (max_shift < min_shift) return result;
  const cv::Rect search(left_window.x - max_shift, window.y, window.width + max_shift - min_shift,
                        window.height);
  if (left_from_aligned != nullptr)
    HorizontalColourBandMapped(left, left_window, *left_from_aligned, workspace.window_band);
  else
    HorizontalColourBand(left, left_window, workspace.window_band);
  const ColourBalance& g = workspace.balance;
  for (int i = 0; i < workspace.window_band.size(); ++i) {
    workspace.window_band.b[i] *= g.gain_b;
    workspace.window_band.g[i] *= g.gain_g;
    workspace.window_band.r[i] *= g.gain_r;
  }
  HorizontalColourBand(right, search, workspace.search_band);
  // Band offset t reads the right band at i + t, the right column
  // left column - (max_shift - t).
  ColourCrossOptions cross;
  cross.min_shift = 0;
  cross.max_shift = max_shift - min_shift;
  cross.min_overlap = window.width;
  cross.subpixel = correspondence.subpixel;
  const ColourCrossResult r =
      ColourCrossOptimize(workspace.window_band, workspace.search_band, cross, workspace.cross);
  if (!r.valid) return result;
  // The back-match's disparity: the left window's column minus the right
  // column it matched (the disparity of what the left window shows).
  result.disparity_whole_px = max_shift - r.shift;
  result.disparity_px = max_shift - r.shift_subpx;
  result.error = r.error;
  result.uniqueness_ratio = r.uniqueness_ratio;
  result.sharpness = r.sharpness;
  result.status = JudgeMatch(r.error, r.uniqueness_ratio, correspondence);
  return result;
}

bool IsLeftRightConsistent(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                           double disparity_px, const LeftRightCheckOptions& options,
                           const CorrespondenceOptions& correspondence, CorrespondenceWorkspace& workspace,
                           const cv::Matx23d* left_from_aligned) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("LeftRightCheckOptions: " + e);
  if (!options.enabled) return true;
  const WindowCorrespondence back = CorrespondBack(left, right, window, disparity_px, options.search_px,
                                                   correspondence, workspace, left_from_aligned);
  if (!back.accepted()) return true;
  return back.disparity_px >= disparity_px - options.tolerance_px;
}

}  // namespace raven
