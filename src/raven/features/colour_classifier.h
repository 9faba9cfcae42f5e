// The per-neighbour decision of the colour contrast classifier, scheme (b)
// (thesis A.2, Figures A.4 "Determining color likeness" and A.5 "Color pixel
// classifier"). The figures are not in the text we have; this follows the
// prose:
//   "The color classifier uses two heuristics. The first is a Boolean
//   decision regarding the similarity of two colors. [...] The second is a
//   decision regarding the dullness of two colors. [...] The decision about
//   similarity between colors hinges on whether the reference pixel is gray
//   or not. The grayness or dullness of a pixel is inversely related to the
//   variance of the pixel channels. The variance is used in a Boolean
//   decision as to whether the reference pixel is duller or more colorful
//   than the neighboring pixel. [...] Relative dullness only introduces a
//   new class when the corresponding parent pixels are also different
//   colors. The resulting 81 classes are compatible with Stop&Go."
//
// For the centre (reference) pixel c and one neighbour n:
//   1. Likeness (A.4). c is gray when dullness(c) <= gray_dullness_threshold.
//      n is alike when colourdist(c, n) (eq. 3-1) <= gray_likeness_threshold
//      for a gray c, <= colour_likeness_threshold otherwise -> digit 1.
//   2. Otherwise - only for different colours, as the thesis says - relative
//      dullness: dullness(n) < dullness(c) - margin -> 0 (n duller),
//      dullness(n) > dullness(c) + margin -> 2 (n more colourful).
//   3. Different colours of about equal dullness (two grays of different
//      brightness, or two hues equally saturated): intensity decides,
//      sum(n) < sum(c) -> 0, else 2. This keeps the classifier a contrast
//      classifier on gray scenes, "compatible with Stop&Go" digit for digit
//      there: 0 where (a) says darker, 2 where it says lighter.
// Digits combine exactly as in (a), class = 27 t + 9 b + 3 l + r, and the
// same 72 classes are valid.
//
// dullness(p) = the population standard deviation of p's three channels in
// 8-bit levels, rounded to the nearest integer (range 0..120), computed
// exactly in integers.
#pragma once

#include <cmath>
#include <cstdint>

#include "raven/features/contrast_class.h"
#include "raven/features/contrast_options.h"

namespace raven {

// 9 * the population variance of (b, g, r) = 3 (b^2 + g^2 + r^2) - (b + g + r)^2,
// exact, in [0, 130050].
constexpr int ChannelSpreadTimes9(int b, int g, int r) {
  const int s = b + g + r;
  return 3 * (b * b + g * g + r * r) - s * s;
}

// floor(sqrt(v)) for integers v in [0, 4 * 130050], exact: there v < 2^24 is
// exact in float and the correctly rounded float root of s^2 - 1 stays
// below s (the gap 1 / (2 s) is far above half a float ulp of s), so the
// truncation never rounds up; the tests check every v of the range. A
// float root because it vectorises.
inline int IntegerSqrt(int v) { return static_cast<int>(std::sqrt(static_cast<float>(v))); }
inline constexpr int kMaxIntegerSqrtArgument = 4 * 130050;

// dullness = round(sqrt(variance)) = round(sqrt(D) / 3), D = 9 * variance.
// floor(sqrt(D) / 3 + 1/2) = floor((sqrt(4 D) + 3) / 6), and because 6 and 3
// are integers the floor of sqrt(4 D) may be taken first. (No ties: sqrt(D)/3
// = k + 1/2 would need 4 D = (6k + 3)^2, an odd square.)
inline int PixelDullness(int b, int g, int r) {
  return (IntegerSqrt(4 * ChannelSpreadTimes9(b, g, r)) + 3) / 6;
}

// Squared eq. 3-1 colour distance, exact, in [0, 195075].
constexpr int ColourDistanceSquared(int b0, int g0, int r0, int b1, int g1, int r1) {
  return (b0 - b1) * (b0 - b1) + (g0 - g1) * (g0 - g1) + (r0 - r1) * (r0 - r1);
}

// The options in the integer form the classifier compares against:
// distance <= L  <=>  distance^2 <= floor(L^2) for an integer distance^2.
struct ColourClassifierLimits {
  int gray_dullness = 0;            // centre gray when dullness <= this
  int gray_likeness_squared = 0;    // floor(gray_likeness_threshold^2)
  int colour_likeness_squared = 0;  // floor(colour_likeness_threshold^2)
  int dullness_margin = 0;

  // options must pass Check().
  static ColourClassifierLimits FromOptions(const ContrastOptions& options);

  // The vector kernels hold d^2 saturated at 65535 in 16-bit lanes, which
  // compares exactly against a limit below 65535 (a likeness threshold
  // below 256 levels); larger limits take the scalar loop.
  constexpr bool SaturatedLanesExact() const {
    return gray_likeness_squared < 65535 && colour_likeness_squared < 65535;
  }
};

// The digit of one neighbour relative to the centre. sum = b + g + r,
// dullness = PixelDullness, distance_squared = ColourDistanceSquared of the
// two pixels.
constexpr int ColourContrastDigit(int centre_sum, int centre_dullness, int neighbour_sum,
                                  int neighbour_dullness, int distance_squared,
                                  const ColourClassifierLimits& limits) {
  const bool centre_is_gray = centre_dullness <= limits.gray_dullness;
  const int likeness_squared =
      centre_is_gray ? limits.gray_likeness_squared : limits.colour_likeness_squared;
  if (distance_squared <= likeness_squared) return kDigitSame;
  if (neighbour_dullness < centre_dullness - limits.dullness_margin) return kDigitDarker;
  if (neighbour_dullness > centre_dullness + limits.dullness_margin) return kDigitLighter;
  return neighbour_sum < centre_sum ? kDigitDarker : kDigitLighter;
}

}  // namespace raven
