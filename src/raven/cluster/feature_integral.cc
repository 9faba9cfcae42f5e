#include "raven/cluster/feature_integral.h"

#include <algorithm>
#include <cstring>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace raven {
namespace {

std::string Describe(const cv::Point& p) {
  return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")";
}

std::string Describe(const cv::Size& s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

}  // namespace

void FeatureIntegral::Build(const std::vector<cv::Point>& points, cv::Size image_size) {
  if (image_size.width <= 0 || image_size.height <= 0)
    throw std::invalid_argument("FeatureIntegral: empty image size " + Describe(image_size));
  size_ = image_size;
  // create() is a no-op at an unchanged size and type: the buffers are
  // allocated once per resolution.
  mask_.create(image_size, CV_8UC1);
  // Row by row (cv::Mat::setTo allocates a scratch buffer on every call).
  for (int y = 0; y < mask_.rows; ++y) std::memset(mask_.ptr<uchar>(y), 0, mask_.cols);
  for (size_t i = 0; i < points.size(); ++i) {
    const cv::Point& p = points[i];
    if (p.x < 0 || p.y < 0 || p.x >= image_size.width || p.y >= image_size.height)
      throw std::invalid_argument("FeatureIntegral: feature point " + std::to_string(i) + " " +
                                  Describe(p) + " is outside the " + Describe(image_size) +
                                  " image");
    uchar& m = mask_.at<uchar>(p.y, p.x);
    // A duplicate would be counted once by the table but twice by anything
    // that loops over the points (the histogram): refuse it rather than let
    // the two disagree.
    if (m != 0)
      throw std::invalid_argument("FeatureIntegral: feature point " + std::to_string(i) + " " +
                                  Describe(p) + " is listed twice");
    m = 1;
  }
  // cv::integral is SIMD-vectorised (about 0.1 ns per pixel, ~8x a scalar
  // loop with its serial running sum) and reuses sat_ at the same size.
  cv::integral(mask_, sat_, CV_32S);
}

namespace {

// The first index i in [lo, hi] with has(i) true, where has is monotone
// (false ... false true ... true) and has(hi) is true. Galloping from lo:
// probes lo, lo+1, lo+3, lo+7, ... then bisects the last gap, so an answer
// d steps away costs O(log d) probes - in zooming the bounds are nearly
// always where they were (d = 0: one probe, a predictable branch), which a
// plain bisection of the whole range would pay log(range) mispredicted
// probes for.
template <class Has>
int GallopFirst(int lo, int hi, const Has& has) {
  if (has(lo)) return lo;
  int known_false = lo;
  int step = 1;
  int probe = lo + 1;
  while (probe < hi && !has(probe)) {
    known_false = probe;
    step *= 2;
    probe = std::min(hi, known_false + step);
  }
  int a = known_false + 1, b = std::min(probe, hi);  // answer in [a, b], has(b)
  while (a < b) {
    const int mid = a + (b - a) / 2;
    if (has(mid))
      b = mid;
    else
      a = mid + 1;
  }
  return a;
}

}  // namespace

cv::Rect FeatureIntegral::BoundingBox(const cv::Rect& rect) const {
  const cv::Rect r = rect & cv::Rect(0, 0, size_.width, size_.height);
  if (r.width <= 0 || r.height <= 0) return {};
  const int x0 = r.x, y0 = r.y, x1 = r.x + r.width, y1 = r.y + r.height;
  if (CountClipped(x0, y0, x1, y1) == 0) return {};
  // Each bound is the first index, counted inward from its side, at which
  // the strip from that side holds a feature: monotone in the index. Top and
  // bottom search only the columns found.
  const auto left_strip = [&](int i) { return CountClipped(x0, y0, x0 + i + 1, y1) > 0; };
  const int left = x0 + GallopFirst(0, x1 - 1 - x0, left_strip);
  const auto right_strip = [&](int i) { return CountClipped(x1 - 1 - i, y0, x1, y1) > 0; };
  const int right = x1 - 1 - GallopFirst(0, x1 - 1 - left, right_strip);
  const auto top_strip = [&](int i) { return CountClipped(left, y0, right + 1, y0 + i + 1) > 0; };
  const int top = y0 + GallopFirst(0, y1 - 1 - y0, top_strip);
  const auto bottom_strip = [&](int i) {
    return CountClipped(left, y1 - 1 - i, right + 1, y1) > 0;
  };
  const int bottom = y1 - 1 - GallopFirst(0, y1 - 1 - top, bottom_strip);
  return {left, top, right - left + 1, bottom - top + 1};
}

int CountFeaturesReference(const std::vector<cv::Point>& points, const cv::Rect& rect) {
  int n = 0;
  for (const cv::Point& p : points) n += rect.contains(p) ? 1 : 0;
  return n;
}

cv::Rect BoundingBoxReference(const std::vector<cv::Point>& points, const cv::Rect& rect) {
  bool any = false;
  int left = 0, right = 0, top = 0, bottom = 0;
  for (const cv::Point& p : points) {
    if (!rect.contains(p)) continue;
    if (!any) {
      left = right = p.x;
      top = bottom = p.y;
      any = true;
    } else {
      left = std::min(left, p.x);
      right = std::max(right, p.x);
      top = std::min(top, p.y);
      bottom = std::max(bottom, p.y);
    }
  }
  if (!any) return {};
  return {left, top, right - left + 1, bottom - top + 1};
}

}  // namespace raven
