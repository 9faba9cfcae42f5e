// Options of contrast point feature extraction: the four schemes of the
// thesis's Figure 4.2 (section 4.3.1) and their thresholds.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace raven {

enum class ContrastScheme {
  // (a) Stop&Go's full-contrast classifier (A.2, Figure A.3) on the
  // supplementary grayscale: each pixel against its four neighbours.
  kFullContrast,
  // (b) The thesis's colour contrast classifier (A.2, Figures A.4, A.5):
  // colour likeness (eq. 3-1) and relative dullness instead of gray levels.
  kColourContrast,
  // (c) Half contrast: (a)'s classes, but of each contrasting horizontal pair
  // only the left pixel is kept (half as many points, 4.3.1).
  kHalfContrast,
  // (d) Half contrast on the horizontally blurred grayscale: the thesis's
  // choice and the input of histogram zooming (3.5, 4.3.2).
  kBlurredHalfContrast,
};

// "full", "colour", "half", "blurred-half" (for flags and reports).
const char* ContrastSchemeName(ContrastScheme scheme);
// The inverse of ContrastSchemeName; also accepts "color". nullopt when unknown.
std::optional<ContrastScheme> ParseContrastScheme(std::string_view name);

struct ContrastOptions {
  ContrastScheme scheme = ContrastScheme::kBlurredHalfContrast;  // the thesis's choice (4.3.2)

  // How the defaults were chosen: on the simulator's "raven" drive (160x120,
  // sensor noise 3 levels per channel, `raven simulate --scenario raven`,
  // every second frame), counting per frame the features inside the truth
  // boxes of signs and vehicles ("target"), of trees, and outside every box
  // ("background": sky, road, grass), and the share of target boxes that
  // get at least 4 features ("hit"). The numbers quoted below are those.

  // --- Gray-level classifier: schemes (a), (c), (d) ---
  // T, 8-bit gray levels, in [0, 254]. A neighbour n of centre c is darker
  // when n < c - T, lighter when n > c + T, the same otherwise. Default 8.
  // Noise: 3 levels per channel is 1.7 on the three-channel mean and 2.45
  // on the difference of two means, so T = 8 is 3.3 deviations (about 0.1%
  // of flat pixels become features). Measured, scheme (a): background
  // features per frame 3062 at T = 4, 1378 at T = 6, 882 at T = 8, 689 at
  // T = 10, with every target hit up to T = 12; scheme (d) hits 100% of the
  // targets at T = 6, 98% at T = 8, 92% at T = 10, 90% at T = 12. T = 8 is
  // where the noise clutter has flattened out and the faint, distant signs
  // (4.3.1: "the barely visible stop sign") are still found.
  int contrast_threshold = 8;

  // --- Horizontal blur: scheme (d) ---
  // Width k of the horizontal binomial kernel (1 x k, weights C(k-1, i) /
  // 2^(k-1)), odd, in [1, 9]; 1 = no blur (then (d) equals (c)). Default 3,
  // the kernel [1 2 1] / 4. Every binomial of width >= 3 has zero response
  // at the period-2 (Nyquist) pattern, the finest texture there is; an odd
  // box does not. Wider kernels also damp coarser texture but flatten edges
  // more (a step keeps 1/2 of its height on one pixel pair at k = 3, 3/8 at
  // k = 5) and spread it over k - 1 pairs. Measured at T = 8 against (c):
  // k = 3 removes 12% of the tree features and keeps 98% of the targets,
  // k = 5 removes 16% but keeps only 93%, k = 7 88%. On foliage finer than a
  // pixel (the tests' synthetic trees) k = 3 removes 60% of the tree
  // features. A purely horizontal blur leaves vertical structure (poles,
  // sign borders) intact along its length. Note: on sharp, high-resolution
  // images (the simulator's 1280x720 frames) the spreading wins and (d)
  // yields more points than (c).
  int blur_width = 3;

  // --- Colour classifier: scheme (b), Figures A.4 and A.5 ---
  // Dullness of a pixel: the standard deviation of its three channels
  // (A.2: "the grayness or dullness of a pixel is inversely related to the
  // variance of the pixel channels"), 8-bit levels, rounded to an integer.
  // Measured medians: asphalt 2-3, buildings 11-16, foliage and the SUV
  // 15-18, grass 25, sky 29-30, sign faces 45-57.
  //
  // The reference (centre) pixel is "gray" when its dullness is <= this,
  // 8-bit levels, in [0, 255]. Default 10: above what noise gives a gray
  // surface (3 levels per channel put 99% of gray pixels below 5.3, and the
  // road's median is 3), below the coloured surfaces. 6 or 15 change the
  // feature counts by about 10%.
  int gray_dullness_threshold = 10;
  // Colour likeness (A.4): a neighbour is "alike" (digit 1) when its eq. 3-1
  // colour distance to the centre is <= the threshold that the centre's
  // grayness selects (A.2: "the decision about similarity between colors
  // hinges on whether the reference pixel is gray or not"). Levels (eq. 3-1
  // units), in [0, 442].
  //
  // Gray reference: differences from a gray pixel are dominated by
  // intensity; a uniform step of s levels in all three channels has
  // distance s * sqrt(3). Default 16 = a step of 9.2 levels, next to (a)'s
  // T = 8, so that on gray surfaces (b) separates what (a) separates; noise
  // alone (3 levels per channel) exceeds 16 in 0.3% of neighbour pairs.
  double gray_likeness_threshold = 16.0;
  // Colourful reference: default 24, 1.5x the gray one. Colour cameras of
  // the thesis's kind (composite video into a frame grabber, or Bayer
  // demosaicing) carry chroma at a fraction of the luma bandwidth, so
  // saturated surfaces show chroma noise and colour fringes that gray ones
  // do not. Measured: with 16 foliage breaks up (1924 tree features per
  // frame, more than (a)'s 1792); with 24 (b) gives 3449 features
  // per frame against (a)'s 3911, 268 on targets against 264, 1490 on trees
  // against 1792 - the "compatible baseline" of 4.3.1; with 32 targets lose
  // features (241).
  double colour_likeness_threshold = 24.0;
  // Relative dullness (A.2) for neighbours that are not alike: neighbour
  // duller than the centre by more than this -> digit 0, more colourful by
  // more than this -> digit 2. 8-bit levels of channel deviation, in
  // [0, 255]. Within the margin the two are equally dull (typically both
  // gray) and dullness says nothing; the digit then follows intensity
  // (darker 0, lighter or equal 2), so that on gray scenes (b) gives (a)'s
  // digits. Default 6: two noise-only gray pixels (3 levels per channel)
  // differ in dullness by more than 6 in under 0.5% of pairs. The margin
  // changes digits only, never which pixels are features.
  int dullness_margin = 6;

  // --- Output ---
  // Also count features per class into ContrastResult::class_histogram
  // (one pass over the points). Off by default: the pipeline does not need it.
  bool compute_class_histogram = false;

  // --- Kernels ---
  // The colour classifier's AVX2 kernels when the CPU has them: each row
  // is deinterleaved once into planes that its three classified rows read,
  // 16 pixels a step in 16-bit lanes (false: the portable 128-bit kernels,
  // which deinterleave every neighbour they read). Both give the
  // reference's features bit for bit.
  bool use_avx2 = true;

  // Empty when valid, else a message naming the bad field and its value.
  std::string Check() const;
};

}  // namespace raven
