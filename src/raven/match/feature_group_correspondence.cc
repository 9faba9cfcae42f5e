#include "raven/match/feature_group_correspondence.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace raven {
namespace {

void CheckImages(const cv::Mat& left, const cv::Mat& right) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3)
    throw std::invalid_argument("CorrespondWindows: images must be CV_8UC3");
  if (left.size() != right.size())
    throw std::invalid_argument("CorrespondWindows: left and right images differ in size");
}

void ApplyGains(ColourBand& band, const ColourBalance& balance) {
  for (int i = 0; i < band.size(); ++i) {
    band.b[i] *= balance.gain_b;
    band.g[i] *= balance.gain_g;
    band.r[i] *= balance.gain_r;
  }
}

}  // namespace

std::string CorrespondenceOptions::Check() const {
  if (!(max_error > 0)) return "max_error: must be > 0";
  if (!(max_uniqueness_ratio > 0 && max_uniqueness_ratio <= 1))
    return "max_uniqueness_ratio: must be in (0, 1]";
  if (min_disparity_px < 0) return "min_disparity_px: must be >= 0";
  if (max_disparity_px >= 0 && max_disparity_px < min_disparity_px)
    return "max_disparity_px: must be >= min_disparity_px (or < 0 for no bound)";
  return {};
}

const char* CorrespondenceStatusName(CorrespondenceStatus status) {
  switch (status) {
    case CorrespondenceStatus::kAccepted: return "accepted";
    case CorrespondenceStatus::kNoRoom: return "no_room";
    case CorrespondenceStatus::kErrorTooHigh: return "error_too_high";
    case CorrespondenceStatus::kAmbiguous: return "ambiguous";
  }
  return "unknown";
}

CorrespondenceStatus JudgeMatch(double error, double uniqueness_ratio, const CorrespondenceOptions& options) {
  if (error > options.max_error) return CorrespondenceStatus::kErrorTooHigh;
  if (uniqueness_ratio > options.max_uniqueness_ratio) return CorrespondenceStatus::kAmbiguous;
  return CorrespondenceStatus::kAccepted;
}

ColourBalance EstimateColourBalance(const cv::Mat& left, const cv::Mat& right) {
  CheckImages(left, right);
  const cv::Scalar ml = cv::mean(left), mr = cv::mean(right);
  auto gain = [](double r, double l) {
    // A channel that is black in one image gives no information.
    if (l < 1.0 || r < 1.0) return 1.0f;
    return static_cast<float>(std::clamp(r / l, 0.5, 2.0));
  };
  return ColourBalance{gain(mr[0], ml[0]), gain(mr[1], ml[1]), gain(mr[2], ml[2])};
}

WindowCorrespondence CorrespondWindow(const cv::Mat& left, const cv::Mat& right,
                                      const cv::Rect& window, const CorrespondenceOptions& options,
                                      const ColourBalance& balance,
                                      CorrespondenceWorkspace& workspace,
                                      const cv::Matx23d* left_from_aligned) {
  WindowCorrespondence result;
  const int width = right.cols;
  // Perspective constraint (3.6): the left band runs from the window's left
  // edge to the image's right edge; the window must fit inside it.
  const int room = width - (window.x + window.width);
  int max_shift = room;
  if (options.max_disparity_px >= 0) max_shift = std::min(max_shift, options.max_disparity_px);
  if (max_shift < options.min_disparity_px) return result;  // kNoRoom
  // The search band needs only reach from the smallest shift to the
  // largest (CorrespondNear searches a few pixels about a disparity that may
  // be large): its sample j is left column window.x + first + j.
  const int first = options.min_disparity_px;
  const int search_width = window.width + max_shift - first;
  HorizontalColourBand(right, window, workspace.window_band);
  const cv::Rect search(window.x + first, window.y, search_width, window.height);
  if (left_from_aligned != nullptr)
    HorizontalColourBandMapped(left, search, *left_from_aligned, workspace.search_band);
  else
    HorizontalColourBand(left, search, workspace.search_band);
  if (options.colour_balance) ApplyGains(workspace.search_band, balance);

  ColourCrossOptions cross;
  cross.min_shift = 0;
  cross.max_shift = max_shift - first;
  cross.min_overlap = window.width;  // the whole window band must overlap
  cross.subpixel = options.subpixel;
  const ColourCrossResult r =
      ColourCrossOptimize(workspace.window_band, workspace.search_band, cross, workspace.cross);
  if (!r.valid) return result;
  result.disparity_whole_px = r.shift + first;
  result.disparity_px = r.shift_subpx + first;
  result.error = r.error;
  result.uniqueness_ratio = r.uniqueness_ratio;
  result.sharpness = r.sharpness;
  result.has_rival = std::isfinite(r.rival_error);
  result.rival_disparity_px = r.rival_shift + first;
  result.status = JudgeMatch(r.error, r.uniqueness_ratio, options);
  return result;
}

WindowCorrespondence CorrespondNear(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                                    double disparity_px, int search_px,
                                    const CorrespondenceOptions& options,
                                    CorrespondenceWorkspace& workspace,
                                    const cv::Matx23d* left_from_aligned) {
  CorrespondenceOptions o = options;
  o.min_disparity_px = std::max(0, static_cast<int>(std::floor(disparity_px)) - search_px);
  o.max_disparity_px = static_cast<int>(std::ceil(disparity_px)) + search_px;
  return CorrespondWindow(left, right, window, o, workspace.balance, workspace, left_from_aligned);
}

void CorrespondWindows(const cv::Mat& left, const cv::Mat& right, std::span<const cv::Rect> windows,
                       const CorrespondenceOptions& options, std::vector<WindowCorrespondence>& out,
                       CorrespondenceWorkspace& workspace, const cv::Matx23d* left_from_aligned) {
  CheckImages(left, right);
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("CorrespondenceOptions: " + e);
  const cv::Rect image(0, 0, right.cols, right.rows);
  workspace.balance = options.colour_balance ? EstimateColourBalance(left, right) : ColourBalance{};
  const ColourBalance balance = workspace.balance;
  out.resize(windows.size());
  for (size_t i = 0; i < windows.size(); ++i) {
    const cv::Rect& w = windows[i];
    if (w.width <= 0 || w.height <= 0 || (w & image) != w)
      throw std::invalid_argument("CorrespondWindows: window " + std::to_string(i) +
                                  " outside the image or empty");
    out[i] = CorrespondWindow(left, right, w, options, balance, workspace, left_from_aligned);
  }
}

}  // namespace raven
