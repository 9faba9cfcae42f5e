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
  const int last = left.cols - 1;
  const float xmax = static_cast<float>(left.cols - 1), ymax = static_cast<float>(left.rows - 1);
  double sum = 0;
  for (int y = window.y; y < window.y + window.height; ++y) {
    const uint8_t* r = right.ptr<uint8_t>(y) + 3 * window.x;
    for (int i = 0; i < window.width; ++i, r += 3) {
      float v[3];
      const double x = window.x + i + disparity_px;
      if (left_from_aligned != nullptr) {
        // Through the registration's transform: bilinear, clamped.
        const cv::Matx23d& m = *left_from_aligned;
        const float fx = std::clamp(static_cast<float>(m(0, 0) * x + m(0, 1) * y + m(0, 2)), 0.0f, xmax);
        const float fy = std::clamp(static_cast<float>(m(1, 0) * x + m(1, 1) * y + m(1, 2)), 0.0f, ymax);
        const int x0 = std::min(static_cast<int>(fx), std::max(0, left.cols - 2));
        const int y0 = std::min(static_cast<int>(fy), std::max(0, left.rows - 2));
        const float ax = fx - x0, ay = fy - y0;
        const uint8_t* p = left.ptr<uint8_t>(y0) + 3 * x0;
        const uint8_t* q = left.rows > 1 ? p + left.step[0] : p;
        const int dx = left.cols > 1 ? 3 : 0;
        for (int c = 0; c < 3; ++c)
          v[c] = (1 - ax) * (1 - ay) * p[c] + ax * (1 - ay) * p[c + dx] + (1 - ax) * ay * q[c] +
                 ax * ay * q[c + dx];
      } else {
        // Along the row: linear between the two columns about x.
        const double fx = std::clamp(x, 0.0, static_cast<double>(last));
        const int x0 = std::min(static_cast<int>(fx), std::max(0, last - 1));
        const int x1 = std::min(x0 + 1, last);
        const float a = static_cast<float>(fx - x0);
        const uint8_t* p = left.ptr<uint8_t>(y);
        for (int c = 0; c < 3; ++c) v[c] = (1 - a) * p[3 * x0 + c] + a * p[3 * x1 + c];
      }
      float d2 = 0;
      for (int c = 0; c < 3; ++c) {
        const float d = gain[c] * v[c] - static_cast<float>(r[c]);
        d2 += d * d;
      }
      sum += std::sqrt(d2);
    }
  }
  return sum / (static_cast<double>(window.width) * window.height);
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
