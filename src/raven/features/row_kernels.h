// One-row kernels behind the whole-image functions, so that the contrast
// extraction can stream an image row by row through a three-row ring
// (contrast_features.cc) instead of writing full intermediate planes: at
// 1280x720 each full plane pass is memory-bound, the ring stays in L1/L2.
// Internal to raven_features; no argument checks.
#pragma once

#include <cstdint>

namespace raven::features_internal {

// (The supplementary grayscale row kernel is raven::SupplementaryGrayRow,
// raven/core/supplementary_gray.h.)

// The horizontal binomial blur of one row (horizontal_blur.h), width odd in
// [1, 9]; out must not overlap in.
void HorizontalBinomialBlurRow(const uint8_t* in, uint8_t* out, int cols, int width);

}  // namespace raven::features_internal
