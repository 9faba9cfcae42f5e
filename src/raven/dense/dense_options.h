// What the dense matcher does and how hard: census window, SGM penalties,
// checks, speckle removal, hole filling, coarse-to-fine levels, threads.
// Defaults chosen by measurement on the Middlebury Aloe pair (half size,
// bad-1.0 with missing pixels counted as bad; bench/dense_bench.cc times
// them against OpenCV).
#pragma once

#include <string>

namespace raven::dense {

// Subpixel refinement of the winning disparity from the aggregated costs of
// its two neighbours.
enum class Subpixel {
  kNone,         // integer disparities
  kParabola,     // vertex of the parabola through the three costs
  kEquiangular,  // vertex of the symmetric V (equal slopes) through them;
                 // suits costs that grow linearly away from the minimum, as
                 // census Hamming costs do (Shimizu & Okutomi 2001)
};

// What fills the pixels the checks rejected.
enum class HoleFill {
  kNone,        // leave them unknown (inf in the PFM)
  kBackground,  // along each row, the smaller (farther) of the nearest valid
                // disparities on the left and on the right; what is hidden
                // in one view is, almost always, background next to a
                // foreground edge (Hirschmüller 2008, 4.3). Rows with no
                // valid pixel are then filled the same way along columns.
};

const char* SubpixelName(Subpixel s);       // "none", "parabola", "equiangular"
const char* HoleFillName(HoleFill h);       // "none", "background"
// Throw std::invalid_argument naming the accepted values.
Subpixel ParseSubpixel(const std::string& name);
HoleFill ParseHoleFill(const std::string& name);

struct DenseOptions {
  // Disparity search range, pixels, inclusive: left column x matches right
  // column x - d (CONTRACT: positive disparity, left-reference map).
  int min_disparity = 0;    // smallest disparity searched (may be negative for converging rigs)
  int max_disparity = 127;  // largest disparity searched; 127: OpenCV's numDisparities = 128
  // Census window, pixels, odd sides, width * height - 1 <= 64 bits. 7x7
  // (48 bits, six byte planes) matched as well as the 9x7 of most census-SGM
  // systems (62 bits, eight planes) on Aloe at three quarters of the cost
  // (bad-1.0 8.15 % vs 8.16 %; 7x5: 8.78, 5x5: 9.28).
  int census_width = 7;
  int census_height = 7;
  // SGM penalties in Hamming-distance units (a census cost is 0..48 for 7x7).
  // Aloe is flat around p1 8..16, p2 64..128 (bad-1.0 8.0..8.4 %).
  int p1 = 10;   // a one-pixel disparity change between neighbours (slanted surfaces)
  int p2 = 96;   // a larger jump; <= 190 so that 8-bit path costs never saturate
  // P2 adaptation to the left image's intensity step g = |I(p) - I(p-r)|:
  // P2(g) = max(p1, p2 * s / (s + g)). Depth edges mostly are intensity edges,
  // so a jump there should cost less (Aloe: 8.7 % without, 8.2 % with). 0:
  // constant P2.
  int p2_gradient_scale = 16;
  // Aggregation paths on the coarsest level (the only level without a
  // pyramid): 4: left-right, right-left, down, up; 8: and the four diagonals.
  int paths = 4;
  // Paths on the finer levels, whose search is already held to a band
  // around the coarser answer: 2 (left-right and right-left, the cheapest:
  // no cost volume is stored, everything happens row by row), 4 or 8.
  int band_paths = 2;
  Subpixel subpixel = Subpixel::kEquiangular;
  // Uniqueness: reject a pixel whose second-best cost (more than one
  // disparity away from the best) is within this many percent of the best
  // (OpenCV's uniquenessRatio). 0: off.
  int uniqueness_percent = 5;
  // Left-right consistency: reject a pixel whose disparity differs from the
  // right image's winner at the matching pixel by more than this. -1: off.
  int lr_tolerance_px = 1;
  // Speckle removal (the regions cv::filterSpeckles finds, hole_fill.h):
  // connected regions of at most speckle_size_px pixels, neighbours within
  // speckle_range_px of each other, are rejected. 0: off.
  int speckle_size_px = 200;  // Aloe: 100 px 8.30 %, 150-200 px 8.15 %, 300 px 8.20 %
  double speckle_range_px = 1.0;
  HoleFill hole_fill = HoleFill::kBackground;
  // Coarse-to-fine: this many half-size levels above the full image; the
  // coarsest searches the whole (scaled) range, every finer level only a
  // band of band_px disparities around twice the coarser answer. -1: as
  // many as bring the coarsest range to at most 64 disparities. 0: one
  // level, the whole range at full size.
  int pyramid_levels = -1;
  int band_px = 16;  // disparities searched per pixel on the finer levels, a multiple of 16
  int threads = 1;   // worker threads (image strips); results do not depend on it

  // Empty when usable; else a message naming the first bad field.
  std::string Check() const;
};

}  // namespace raven::dense
