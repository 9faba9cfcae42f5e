// The coarse-to-fine matcher's image pyramid: each level half the size of
// the one below, every coarse pixel the rounded mean of a 2x2 block (the
// last column and row repeated where a side is odd). A fixed 2:1 ratio keeps
// disparities exactly twice as large one level down, and rows of the output
// depend on two input rows only, so that strips can be made in parallel.
#pragma once

#include <opencv2/core.hpp>

namespace raven::dense {

// Size of the level above an image of this size: ((w + 1) / 2, (h + 1) / 2).
inline cv::Size HalfSize(cv::Size s) { return {(s.width + 1) / 2, (s.height + 1) / 2}; }

// Rows [y0, y1) of dst = src halved: dst(x, y) = (a + b + c + d + 2) / 4
// over src(2x .. 2x+1, 2y .. 2y+1), indices clamped to the image. src, dst:
// CV_8UC1, dst already sized HalfSize(src.size()).
void HalveImageRows(const cv::Mat& src, cv::Mat& dst, int y0, int y1);

}  // namespace raven::dense
