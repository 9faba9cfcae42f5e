#include "raven/match/patch_check.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace raven {

std::string PatchCheckOptions::Check() const {
  if (!(std::isfinite(max_ratio) && max_ratio > 0)) return "max_ratio: must be finite and > 0";
  return {};
}

double PatchColourDistance(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                           double disparity_px, const ColourBalance& balance,
                           const cv::Matx23d* left_from_aligned) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3 || left.size() != right.size())
    throw std::invalid_argument("PatchColourDistance: need two CV_8UC3 images of one size");
  if (window.width <= 0 || window.height <= 0 ||
      (window & cv::Rect(0, 0, right.cols, right.rows)) != window)
    throw std::invalid_argument("PatchColourDistance: window must be non-empty and inside the image");
  if (!std::isfinite(disparity_px))
    throw std::invalid_argument("PatchColourDistance: disparity must be finite");
  const float gain[3] = {balance.gain_b, balance.gain_g, balance.gain_r};
  // A large window (hd) is sampled on a grid of at most kGrid x kGrid of its
  // pixels: a mean distance needs no more, and the check stays two small
  // sums per window.
  constexpr int kGrid = 64;
  const int stride = std::max(1, (std::max(window.width, window.height) + kGrid - 1) / kGrid);
  const int last = left.cols - 1;
  // Without a transform the left column is window column + disparity on
  // every row: its whole part and fraction are the same for all pixels.
  const int whole = static_cast<int>(std::floor(disparity_px));
  const float frac = static_cast<float>(disparity_px - whole);
  double sum = 0;
  int count = 0;
  for (int y = window.y; y < window.y + window.height; y += stride) {
    const uint8_t* r = right.ptr<uint8_t>(y);
    const uint8_t* row = left.ptr<uint8_t>(y);
    for (int x = window.x; x < window.x + window.width; x += stride) {
      float v[3];
      const uint8_t* q = r + 3 * x;
      if (left_from_aligned != nullptr) {
        // Through the registration's transform: bilinear, clamped.
        const cv::Matx23d& m = *left_from_aligned;
        const double lx = x + disparity_px;
        BilinearColourAt(left, static_cast<float>(m(0, 0) * lx + m(0, 1) * y + m(0, 2)),
                         static_cast<float>(m(1, 0) * lx + m(1, 1) * y + m(1, 2)), v);
      } else {
        // Along the row, linear between the two columns about x + disparity
        // (clamped to the image: past its right edge, its last column).
        int x0 = x + whole, x1 = x0 + 1;
        float a = frac;
        if (x0 < 0) {
          x0 = x1 = 0;
        } else if (x1 > last) {
          x0 = x1 = last;
        }
        if (x0 == x1) a = 0;
        const uint8_t* p0 = row + 3 * x0;
        const uint8_t* p1 = row + 3 * x1;
        for (int c = 0; c < 3; ++c) v[c] = p0[c] + a * (p1[c] - p0[c]);
      }
      float d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const float d = gain[c] * v[c] - static_cast<float>(q[c]);
        d2 += d * d;
      }
      sum += std::sqrt(d2);
      ++count;
    }
  }
  return sum / count;
}

bool PatchAgrees(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window, double disparity_px,
                 const WindowCorrespondence& match, const PatchCheckOptions& options,
                 const CorrespondenceWorkspace& workspace, const cv::Matx23d* left_from_aligned) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("PatchCheckOptions." + e);
  if (!options.enabled || !match.has_rival) return true;
  const double own = PatchColourDistance(left, right, window, disparity_px, workspace.balance, left_from_aligned);
  const double rival = PatchColourDistance(left, right, window, match.rival_disparity_px, workspace.balance,
                                           left_from_aligned);
  return own <= options.max_ratio * rival;
}

}  // namespace raven
