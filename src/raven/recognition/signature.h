// Multiscale nominal-frequency signatures (thesis 3.8, eq. 3-20, Figures
// 3.13-3.14).
//
// An object's window (its bounding box in the image) is
//   1. classified by aspect ratio (width / height) into the nearest of the
//      five classes 1/4, 1/2, 1, 2, 4 (nearest in log ratio, so the class
//      boundaries are at sqrt(2) times a class ratio);
//   2. warped ("distorted and scaled") to that class's shape with the larger
//      side 16 px: 4x16, 8x16, 16x16, 16x8 or 16x4 (width x height);
//   3. cut, at the coarsest level, into the fewest square sub-images that
//      tile it (one 16x16, two 8x8, four 4x4), and at each finer level into
//      four times as many sub-images of half the size, down to 2x2 -- so a
//      16x16 object has 4 levels (1 + 4 + 16 + 64 = 85 sub-images), a 16x8
//      one 3 levels (2 + 8 + 32 = 42) and a 16x4 one 2 levels (4 + 16 = 20);
//   4. summarised per sub-image by its nominal frequency F (eq. 3-20):
//        F = sum_jk sqrt(j^2 + k^2) |C_jk| / ((r / sqrt 2) sum_jk |C_jk|),
//      j, k = -r/2+1 .. r/2, C the r x r DFT of the sub-image. F is the
//      magnitude-weighted mean spatial frequency normalised by the largest
//      one (r / sqrt 2), so F is in [0, 1]. The DC term is in the sums as
//      the equation has it: it weighs 0 in the numerator, so F also says
//      how much of the sub-image's energy is contrast rather than mean
//      level (a flat sub-image has F = 0).
//
// What phase information is kept, and why. No DFT phase angle is stored:
// per sub-image only the magnitudes enter F (the thesis: "resulting phase
// information is discarded and coefficient magnitudes are saved"). The
// phase information of the signature is the POSITION of each sub-image:
// the F values of a level are stored in raster order of their tiles, so a
// level of tile size r says where in the object the frequency content lies
// to within r pixels. That is the coarse part of what the phases of the
// coarser level's DFT encode (where the energy is), and it doubles in
// resolution at each finer level: "each increase in detail introduces more
// phase information into the signature". Keeping the tile layout instead
// of the angles is deliberate: the phase of a 16x16 or 8x8 DFT of a
// 3-pixel sign upsampled to 16 px changes wholesale with a half-pixel shift
// of the box, a few degrees of rotation or noise, while |C| and the tile
// layout change smoothly; and a circular shift inside a tile leaves F
// exactly unchanged.
//
// Colour (extension; the thesis does not say which image it transformed):
// by default F is computed separately on the B, G and R planes of the warped
// window (SignaturePlanes::kBgr), so each sub-image carries three values. A
// red sign and a yellow one of the same shape differ in how much contrast
// each plane sees (white text on red is strong in G and B, weak in R). F of
// a plane is invariant to a gain on that plane (numerator and denominator
// scale alike), so the signature is invariant to illumination scaling and
// to a white-balance change. kGray computes F on the supplementary
// grayscale (B + G + R) / 3 of thesis 3.3, one value per sub-image.
//
// Chromaticity (extension, SignatureOptions::chromaticity, on by default):
// F weighs the DC coefficient C_00 by zero, so F says nothing about a
// sub-image's colour -- a flat red and a flat yellow sub-image both have F
// = 0. Each sub-image therefore also carries the ratios of its DC
// magnitudes over the planes, |C_00(B)| / sum and |C_00(R)| / sum (sum over
// B, G, R): its chromaticity, invariant to illumination scaling like F. At
// 25-50 m a sign is 3-7 pixels across and colour is most of what is left
// to tell it by; the evaluation measures both (README).
//
// Coverage: each sub-image also gets a weight in [0, 1], the mean of an
// optional object mask (a PNG's alpha) over it, 1 without a mask. Library
// views use it so that sub-images that show only background do not count
// in the comparison (the thesis's 4.6.1: thresholds "that vary spatially
// for each object ... will help to eliminate the effect of background").
//
// Layout of Signature::values: level by level, coarse to fine; within a
// level, tiles in raster order (row of tiles by row of tiles); within a
// tile, F of the planes (B, G, R or the one gray value), then, with
// chromaticity, the B and R chromaticities.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

namespace raven::recognition {

// The thesis's warp size: the larger side of the warped window. Fixed, not
// an option: the sub-image sizes (16, 8, 4, 2) are powers of two for the
// FFT ("the FFT operates optimally on vector lengths which are powers of
// two") and the fast kernels are compiled for exactly these sizes.
inline constexpr int kSignatureSizePx = 16;
// Smallest sub-image: "the lower bound of 2x2".
inline constexpr int kMinTilePx = 2;
// Frequency scales = sub-image sizes 16, 8, 4, 2; scale index s has tiles of
// kSignatureSizePx >> s pixels.
inline constexpr int kNumScales = 4;
inline constexpr int ScaleTilePx(int scale) { return kSignatureSizePx >> scale; }

// The five aspect classes, width / height, from tall to wide.
enum class AspectClass : int { kQuarter = 0, kHalf = 1, kSquare = 2, kDouble = 3, kQuadruple = 4 };
inline constexpr int kNumAspectClasses = 5;

// width / height of the class: 0.25, 0.5, 1, 2, 4.
double AspectRatio(AspectClass aspect);
// "1/4", "1/2", "1", "2", "4".
std::string AspectClassName(AspectClass aspect);
// The inverse of AspectClassName; nullopt for anything else.
std::optional<AspectClass> ParseAspectClass(std::string_view name);
// The nearest class in log ratio to width_px / height_px (both >= 1;
// throws std::invalid_argument otherwise). Exactly between two classes
// (ratio sqrt 2 times a class) goes to the squarer one.
AspectClass ClassifyAspect(int width_px, int height_px);

// One level of a signature: tiles of tile_px x tile_px, tiles_x by tiles_y.
struct SignatureLevel {
  int tile_px = 0;
  int tiles_x = 0;
  int tiles_y = 0;
  int first_tile = 0;  // index of the level's first tile in the whole signature
  int scale = 0;       // frequency-scale index: tile_px == ScaleTilePx(scale)
  int tiles() const { return tiles_x * tiles_y; }
};

// Figure 3.14 for one aspect class.
struct SignatureLayout {
  AspectClass aspect = AspectClass::kSquare;
  int width_px = 0;   // warped width
  int height_px = 0;  // warped height
  std::vector<SignatureLevel> levels;  // coarse to fine
  int total_tiles = 0;
};

// The layout of a class (static storage; the reference stays valid).
const SignatureLayout& LayoutFor(AspectClass aspect);

enum class SignaturePlanes : int {
  kBgr = 0,   // F of the B, G and R planes: 3 values per sub-image (default)
  kGray = 1,  // F of (B + G + R) / 3: 1 value per sub-image
};
std::string SignaturePlanesName(SignaturePlanes planes);  // "bgr", "gray"
std::optional<SignaturePlanes> ParseSignaturePlanes(std::string_view name);
inline int PlaneCount(SignaturePlanes planes) { return planes == SignaturePlanes::kBgr ? 3 : 1; }
// Values per sub-image: the planes' F, plus 2 with chromaticity.
inline int ValuesPerTile(SignaturePlanes planes, bool chromaticity) {
  return PlaneCount(planes) + (chromaticity ? 2 : 0);
}

struct SignatureOptions {
  // Which image planes get a nominal frequency per sub-image. kBgr: three
  // (colour); kGray: the thesis-like single grayscale value.
  SignaturePlanes planes = SignaturePlanes::kBgr;
  // Also store each sub-image's chromaticity (see the top of this file).
  // On: measured far fewer mistakes on the sign evaluation (README).
  bool chromaticity = true;

  // Empty when valid, else a message naming the bad field.
  std::string Check() const;
};

// A computed signature.
struct Signature {
  AspectClass aspect = AspectClass::kSquare;
  SignaturePlanes planes = SignaturePlanes::kBgr;
  bool chromaticity = true;
  // LayoutFor(aspect).total_tiles * ValuesPerTile(planes, chromaticity)
  // values in [0, 1], in the order described at the top of this file.
  std::vector<float> values;
  // Per tile: mean mask coverage in [0, 1] (1 everywhere without a mask).
  std::vector<float> coverage;
};

// Scratch memory of ComputeSignature: after the first call for a box of a
// given size, later calls with boxes no larger allocate nothing. The
// members are internal to signature.cc.
struct SignatureWorkspace {
  std::vector<int> first_x, first_y;      // per output pixel: first source index of its taps
  std::vector<int> count_x, count_y;      // per output pixel: number of taps
  std::vector<float> weight_x, weight_y;  // the tap weights, packed in output order
  std::vector<float> rows;                // vertically resampled box rows: B, G, R per box column
  std::vector<float> mask_rows;           // the same for the mask (coverage 0..1), when there is one
  std::vector<float> weight_sum_x;        // per output column: the sum of its tap weights
  std::vector<float> warped;              // the warped window, 4 floats per pixel (B, G, R, mask)
  std::vector<float> gray;                // kGray: (B + G + R) / 3 of the warped window
  std::vector<float> tile_sums;           // per tile of every level: sums of the warped B, G, R, mask
};

// The warp of step 2 on its own: resamples box of image (CV_8UC3 BGR, any
// stride) to the class shape as 4 floats per pixel (B, G, R in 0..255 and
// the mask coverage in [0, 1]), row-major, width_px * height_px pixels.
// Enlarging interpolates bilinearly (pixel centres aligned, edges clamped
// to the box); shrinking averages the exact area each output pixel covers,
// so a big box is not aliased. mask: empty, or CV_8UC1 of image's size
// (0..255). Throws std::invalid_argument for another image type, a mask of
// another size or type, or a box that is empty or not inside the image.
// The result is workspace.warped.
void WarpWindow(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box,
                AspectClass aspect, SignatureWorkspace& workspace);

// The signature of the window box of image (CV_8UC3 BGR). mask as for
// WarpWindow. out's vectors are resized (capacity reused): a warm workspace
// and out allocate nothing. Throws std::invalid_argument as WarpWindow and
// when options.Check() fails.
void ComputeSignature(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box,
                      const SignatureOptions& options, SignatureWorkspace& workspace,
                      Signature& out);
inline void ComputeSignature(const cv::Mat& image, const cv::Rect& box,
                             const SignatureOptions& options, SignatureWorkspace& workspace,
                             Signature& out) {
  ComputeSignature(image, cv::Mat(), box, options, workspace, out);
}

// ---- Reference implementation (STYLE.md "Hot loops") --------------------

// eq. 3-20 by its definition: the r x r DFT of tile (row-major floats,
// row stride `stride` floats, element step `step` floats) in double
// precision, direct summation over j, k = -r/2+1 .. r/2. r must be a power
// of two >= 2 (throws std::invalid_argument otherwise). 0 for a tile whose
// DFT is all zero.
double NominalFrequencyReference(const float* tile, int r, int stride, int step = 1);

// The whole signature with NominalFrequencyReference per tile and plane
// (and the chromaticities in double precision), on the same warp. The fast ComputeSignature (single-precision FFTs) agrees
// with it to within 1e-5 per value; tests check that.
Signature ComputeSignatureReference(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box,
                                    const SignatureOptions& options);

}  // namespace raven::recognition
