// Contrast point features of one image (thesis 2.3 "image point isolation",
// 4.3.1, Appendix A.2): which pixels are features and in which contrast
// class. The output of every feature extraction scheme and the input of
// histogram zooming (3.5) and of the Stop&Go correspondence (A.3).
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace raven {

// A contrast class: the four neighbours (top, bottom, left, right) each
// darker / same / lighter than the centre pixel, coded base 3 as
//   class = 27 * top + 9 * bottom + 3 * left + right, digit 0 = darker,
//   1 = same, 2 = lighter   (81 classes, Figure A.3).
// kNoFeature marks pixels that are not features (the homogeneous class 40
// and the eight horizontal-only classes are never features: 72 valid).
// contrast_class.h has the helpers: ContrastClassOf, DigitsOfContrastClass,
// IsValidContrastClass and the table of the 72 valid classes;
// contrast_features.h the extraction that fills a FeatureSet.
using ContrastClass = uint8_t;
inline constexpr ContrastClass kNoFeature = 255;
inline constexpr int kNumContrastClasses = 81;

struct FeatureSet {
  // CV_8UC1, the image's size: the contrast class of each feature pixel,
  // kNoFeature elsewhere. Buffers are reused across frames.
  cv::Mat classes;
  // The feature pixels in row-major order (row, then column), (x = column,
  // y = row), zero-based.
  std::vector<cv::Point> points;

  void Clear() { points.clear(); }
};

}  // namespace raven
