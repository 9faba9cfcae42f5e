// Counting feature points in rectangles, the inner operation of histogram
// zooming (thesis 3.5): every shrink iteration asks, for each of a window's
// four edges, how many features lie within a small distance of it, and what
// the bounding box of the window's features is.
//
// FeatureIntegral answers a count in O(1) from a summed-area table of the
// feature mask, built once per frame; a bounding box costs O(log d) counts
// per side, d the distance of the bound from that side (galloping search on
// monotone prefix counts: in zooming, bounds rarely move far between
// iterations, so this is ~4-8 counts). The plain references
// below loop over the points and are the test oracle for both.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace raven {

class FeatureIntegral {
 public:
  // Builds the table for `points` (x = column, y = row, zero-based) of an
  // image of `image_size`. Every point must lie inside the image and appear
  // once (a FeatureSet lists feature PIXELS): throws std::invalid_argument
  // naming the first offending point otherwise, or when the size is empty.
  // Buffers are reused: no allocation when built again at the same size.
  void Build(const std::vector<cv::Point>& points, cv::Size image_size);

  cv::Size image_size() const { return size_; }

  // Number of feature points in `rect` ∩ image (0 for an empty rect). O(1).
  int Count(const cv::Rect& rect) const {
    const cv::Rect r = rect & cv::Rect(0, 0, size_.width, size_.height);
    if (r.width <= 0 || r.height <= 0) return 0;
    return CountClipped(r.x, r.y, r.x + r.width, r.y + r.height);
  }

  // The smallest rectangle holding every feature point of `rect` ∩ image;
  // an empty cv::Rect() when there is none. O(log) counts per side.
  cv::Rect BoundingBox(const cv::Rect& rect) const;

  // The table, CV_32SC1 of (height + 1) x (width + 1): entry (y, x) is the
  // number of features with row < y and column < x. Exposed for tests.
  const cv::Mat& table() const { return sat_; }
  // The feature mask, CV_8UC1 of the image size, 1 at feature pixels.
  const cv::Mat& mask() const { return mask_; }

 private:
  // Features in columns [x0, x1) and rows [y0, y1), all inside the image.
  int CountClipped(int x0, int y0, int x1, int y1) const {
    const int* top = sat_.ptr<int>(y0);
    const int* bottom = sat_.ptr<int>(y1);
    return bottom[x1] - bottom[x0] - top[x1] + top[x0];
  }

  cv::Size size_;
  cv::Mat mask_;
  cv::Mat sat_;
};

// References: loop over the points. Same meaning as FeatureIntegral's
// members (points outside the image are simply never inside `rect` ∩ image,
// so the caller clips; no validation here).
int CountFeaturesReference(const std::vector<cv::Point>& points, const cv::Rect& rect);
cv::Rect BoundingBoxReference(const std::vector<cv::Point>& points, const cv::Rect& rect);

// The reference as a counter with FeatureIntegral's interface, so that the
// whole zooming algorithm can be run on it (HistogramZoomReference).
class ReferenceFeatureCounter {
 public:
  ReferenceFeatureCounter(const std::vector<cv::Point>& points, cv::Size image_size)
      : points_(&points), size_(image_size) {}
  cv::Size image_size() const { return size_; }
  int Count(const cv::Rect& rect) const {
    return CountFeaturesReference(*points_, rect & cv::Rect(0, 0, size_.width, size_.height));
  }
  cv::Rect BoundingBox(const cv::Rect& rect) const {
    return BoundingBoxReference(*points_, rect & cv::Rect(0, 0, size_.width, size_.height));
  }

 private:
  const std::vector<cv::Point>* points_;
  cv::Size size_;
};

}  // namespace raven
