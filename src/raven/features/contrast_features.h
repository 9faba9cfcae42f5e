// Contrast point feature extraction (thesis 2.3 "image point isolation",
// 4.3.1 and Figure 4.2, Appendix A.2): which pixels are features and their
// contrast class, by one of four schemes (ContrastScheme).
//
// Common rules, all schemes:
// - A pixel's class codes its four neighbours (top, bottom, left, right)
//   relative to itself, class = 27 t + 9 b + 3 l + r (contrast_class.h).
// - Only pixels with all four neighbours can be classified: the outermost
//   rows and columns are never features (an image under 3 x 3 has none).
// - A class is a feature only when valid: the homogeneous class and the 8
//   horizontal-only classes are dropped (A.2), 72 remain.
// - Half contrast ((c), (d)) keeps a pixel only when its RIGHT neighbour
//   differs from it. Contrast is mutual (2.3: "contrast features always
//   occur in adjacent pairs, which follows from the fact that pixels are
//   mutually similar or dissimilar"): with the gray classifier, pixel x's
//   right digit differs exactly when pixel x+1's left digit does, so full
//   contrast reports both members of every contrasting horizontal pair and
//   half contrast only the left one: one point per row where a vertical
//   edge is crossed, instead of two. The kept pixel still records its full
//   four-neighbour class.
//
// Output: FeatureSet (feature_set.h): `classes` CV_8UC1 of the image's size,
// kNoFeature where no feature; `points` the features in row-major order.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/features/contrast_class.h"
#include "raven/features/contrast_options.h"
#include "raven/features/feature_set.h"

namespace raven {

// The gray-level classifier's digit for one neighbour (schemes a, c, d; A.2,
// Figure A.3): darker when n < c - T, lighter when n > c + T, else the same.
// Gray levels in [0, 255]; threshold = ContrastOptions::contrast_threshold.
constexpr int GrayContrastDigit(int centre, int neighbour, int threshold) {
  if (neighbour < centre - threshold) return kDigitDarker;
  if (neighbour > centre + threshold) return kDigitLighter;
  return kDigitSame;
}

struct ContrastResult {
  int feature_count = 0;      // == FeatureSet::points.size()
  int classified_pixels = 0;  // pixels with four neighbours: (rows - 2) * (cols - 2), or 0
  // Features per class (index = class, 0..80; the 9 invalid entries stay 0).
  // Filled only when ContrastOptions::compute_class_histogram, else all 0.
  std::array<int, kNumContrastClasses> class_histogram{};
};

// Scratch rows reused across frames, so that a call allocates nothing once
// warm (only when the image width grows). The extraction streams the image
// row by row through three-row rings instead of full intermediate planes:
// at 1280x720 every extra full-plane pass is memory-bound. (For the
// intermediate images themselves, e.g. to draw them, call
// raven::SupplementaryGray (core) and HorizontalBinomialBlur.)
struct ContrastWorkspace {
  // Gray-level schemes: three rows of the image being classified (gray, or
  // blurred gray for scheme d) and one gray row, the blur's input.
  std::vector<uint8_t> ring;
  std::vector<uint8_t> gray_row;
  // Colour scheme: B + G + R and dullness of three rows.
  std::vector<uint16_t> sum_ring;
  std::vector<uint8_t> dullness_ring;
  // ... and, for the AVX2 kernels, the B, G and R planes of the three rows.
  std::vector<uint8_t> plane_ring;
};

// Extracts the contrast features of a colour image by options.scheme.
// bgr: CV_8UC3, non-empty, any stride (a view into a larger image is fine).
// out.classes is (re)allocated only when the size changes; out.points is
// cleared and refilled, keeping its capacity (the first call for a size
// reserves room for 1/8 of the pixels), so that once warm a call does not
// allocate. Throws std::invalid_argument for another image type, an empty
// image, or options that fail Check(). Returns the statistics.
ContrastResult ExtractContrastFeatures(const cv::Mat& bgr, const ContrastOptions& options,
                                       FeatureSet& out, ContrastWorkspace& workspace);

// The gray-level schemes (a), (c), (d) from a supplementary grayscale image
// the caller already has (e.g. the capture stage's, 3.3): gray CV_8UC1,
// non-empty. Same output as ExtractContrastFeatures on the colour image the
// gray came from. Throws std::invalid_argument for kColourContrast (it needs
// colour), another type, or an empty image.
ContrastResult ExtractContrastFeaturesFromGray(const cv::Mat& gray, const ContrastOptions& options,
                                               FeatureSet& out, ContrastWorkspace& workspace);

// Plain per-pixel implementation of every scheme, written for reading, not
// speed; the fast functions above are tested bit for bit against it. Same
// preconditions and output.
ContrastResult ExtractContrastFeaturesReference(const cv::Mat& bgr, const ContrastOptions& options,
                                                FeatureSet& out);

}  // namespace raven
