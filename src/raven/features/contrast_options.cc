#include "raven/features/contrast_options.h"

#include <cmath>
#include <sstream>

#include "raven/features/colour_classifier.h"
#include "raven/features/horizontal_blur.h"

namespace raven {
namespace {

std::string Describe(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

// The largest eq. 3-1 distance of two 8-bit colours is 255 * sqrt(3) = 441.7;
// a larger threshold would make every pair alike.
constexpr double kMaxLikenessThreshold = 442.0;

}  // namespace

const char* ContrastSchemeName(ContrastScheme scheme) {
  switch (scheme) {
    case ContrastScheme::kFullContrast: return "full";
    case ContrastScheme::kColourContrast: return "colour";
    case ContrastScheme::kHalfContrast: return "half";
    case ContrastScheme::kBlurredHalfContrast: return "blurred-half";
  }
  return "unknown";
}

std::optional<ContrastScheme> ParseContrastScheme(std::string_view name) {
  if (name == "full") return ContrastScheme::kFullContrast;
  if (name == "colour" || name == "color") return ContrastScheme::kColourContrast;
  if (name == "half") return ContrastScheme::kHalfContrast;
  if (name == "blurred-half") return ContrastScheme::kBlurredHalfContrast;
  return std::nullopt;
}

std::string ContrastOptions::Check() const {
  switch (scheme) {
    case ContrastScheme::kFullContrast:
    case ContrastScheme::kColourContrast:
    case ContrastScheme::kHalfContrast:
    case ContrastScheme::kBlurredHalfContrast: break;
    default: return "scheme is not a ContrastScheme value: " + std::to_string(static_cast<int>(scheme));
  }
  if (contrast_threshold < 0 || contrast_threshold > 254)
    return "contrast_threshold must be in [0, 254] gray levels, got " + std::to_string(contrast_threshold);
  if (blur_width < 1 || blur_width > kMaxHorizontalBlurWidth || blur_width % 2 == 0)
    return "blur_width must be odd in [1, " + std::to_string(kMaxHorizontalBlurWidth) + "] pixels, got " +
           std::to_string(blur_width);
  if (gray_dullness_threshold < 0 || gray_dullness_threshold > 255)
    return "gray_dullness_threshold must be in [0, 255] levels, got " +
           std::to_string(gray_dullness_threshold);
  if (!(gray_likeness_threshold >= 0.0 && gray_likeness_threshold <= kMaxLikenessThreshold))
    return "gray_likeness_threshold must be in [0, 442] levels (eq. 3-1), got " +
           Describe(gray_likeness_threshold);
  if (!(colour_likeness_threshold >= 0.0 && colour_likeness_threshold <= kMaxLikenessThreshold))
    return "colour_likeness_threshold must be in [0, 442] levels (eq. 3-1), got " +
           Describe(colour_likeness_threshold);
  if (dullness_margin < 0 || dullness_margin > 255)
    return "dullness_margin must be in [0, 255] levels, got " + std::to_string(dullness_margin);
  return {};
}

ColourClassifierLimits ColourClassifierLimits::FromOptions(const ContrastOptions& options) {
  ColourClassifierLimits limits;
  limits.gray_dullness = options.gray_dullness_threshold;
  // Squares of at most 442 fit easily; floor() makes "d^2 <= limit" on the
  // integer d^2 the same as "d <= L" on the reals.
  limits.gray_likeness_squared =
      static_cast<int>(std::floor(options.gray_likeness_threshold * options.gray_likeness_threshold));
  limits.colour_likeness_squared = static_cast<int>(
      std::floor(options.colour_likeness_threshold * options.colour_likeness_threshold));
  limits.dullness_margin = options.dullness_margin;
  return limits;
}

}  // namespace raven
