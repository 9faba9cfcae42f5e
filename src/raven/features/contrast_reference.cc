// The plain per-pixel implementation of every scheme: the definition the
// fast kernels (contrast_features.cc) are tested against bit for bit. Written
// to be read next to the thesis, not to be fast.
#include <cstdint>

#include "raven/features/colour_classifier.h"
#include "raven/features/contrast_features.h"
#include "raven/features/contrast_internal.h"
#include "raven/features/horizontal_blur.h"
#include "raven/core/supplementary_gray.h"

namespace raven {
namespace {

using contrast_internal::CheckImageOrThrow;
using contrast_internal::CheckOptionsOrThrow;

// Offsets of the four neighbours in the class's digit order.
struct Offset {
  int dx, dy;
};
constexpr Offset kTop{0, -1}, kBottom{0, 1}, kLeft{-1, 0}, kRight{1, 0};

// Whether a classified pixel is kept, by scheme.
bool Keep(ContrastScheme scheme, int contrast_class) {
  if (!IsValidContrastClass(contrast_class)) return false;  // A.2: 72 valid classes
  if (scheme == ContrastScheme::kHalfContrast || scheme == ContrastScheme::kBlurredHalfContrast)
    return DigitsOfContrastClass(contrast_class).right != kDigitSame;  // left member of the pair
  return true;
}

// (a), (c), (d): the gray-level classifier on `gray`.
int GrayClass(const cv::Mat& gray, int x, int y, int threshold) {
  const int centre = gray.at<uint8_t>(y, x);
  const auto digit = [&](Offset o) {
    return GrayContrastDigit(centre, gray.at<uint8_t>(y + o.dy, x + o.dx), threshold);
  };
  return ContrastClassOf(digit(kTop), digit(kBottom), digit(kLeft), digit(kRight));
}

// (b): the colour classifier (colour_classifier.h) on the BGR image.
int ColourClass(const cv::Mat& bgr, int x, int y, const ColourClassifierLimits& limits) {
  const cv::Vec3b& c = bgr.at<cv::Vec3b>(y, x);
  const int centre_sum = c[0] + c[1] + c[2];
  const int centre_dullness = PixelDullness(c[0], c[1], c[2]);
  const auto digit = [&](Offset o) {
    const cv::Vec3b& n = bgr.at<cv::Vec3b>(y + o.dy, x + o.dx);
    return ColourContrastDigit(centre_sum, centre_dullness, n[0] + n[1] + n[2],
                               PixelDullness(n[0], n[1], n[2]),
                               ColourDistanceSquared(c[0], c[1], c[2], n[0], n[1], n[2]), limits);
  };
  return ContrastClassOf(digit(kTop), digit(kBottom), digit(kLeft), digit(kRight));
}

}  // namespace

ContrastResult ExtractContrastFeaturesReference(const cv::Mat& bgr, const ContrastOptions& options,
                                                FeatureSet& out) {
  constexpr const char* kFunction = "ExtractContrastFeaturesReference";
  CheckOptionsOrThrow(options, kFunction);
  CheckImageOrThrow(bgr, CV_8UC3, out, kFunction);

  // The image the gray-level classifier looks at: the supplementary
  // grayscale (3.3), horizontally blurred for scheme (d).
  cv::Mat gray, blurred;
  const cv::Mat* classified = nullptr;
  if (options.scheme != ContrastScheme::kColourContrast) {
    SupplementaryGrayReference(bgr, gray);
    classified = &gray;
    if (options.scheme == ContrastScheme::kBlurredHalfContrast) {
      HorizontalBinomialBlurReference(gray, options.blur_width, blurred);
      classified = &blurred;
    }
  }
  const ColourClassifierLimits limits = ColourClassifierLimits::FromOptions(options);

  out.classes.create(bgr.size(), CV_8UC1);
  out.classes.setTo(kNoFeature);
  out.points.clear();
  // Border pixels lack a neighbour and are never features.
  for (int y = 1; y + 1 < bgr.rows; ++y)
    for (int x = 1; x + 1 < bgr.cols; ++x) {
      const int contrast_class = options.scheme == ContrastScheme::kColourContrast
                                     ? ColourClass(bgr, x, y, limits)
                                     : GrayClass(*classified, x, y, options.contrast_threshold);
      if (!Keep(options.scheme, contrast_class)) continue;
      out.classes.at<uint8_t>(y, x) = static_cast<uint8_t>(contrast_class);
      out.points.emplace_back(x, y);
    }
  return contrast_internal::MakeResult(out, options);
}

}  // namespace raven
