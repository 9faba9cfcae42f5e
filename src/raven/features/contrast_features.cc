// The fast extraction, tested bit for bit against contrast_reference.cc.
//
// Structure: the image streams through row by row. Row y + 1 of the image
// being classified (gray; blurred gray; or, for the colour scheme, the
// per-pixel sum and dullness) is computed into a three-row ring, then row y
// is classified from rows y - 1, y, y + 1: the input is read once and the
// class map written once, with no full-size intermediate plane written and
// read back (at 1280x720 a plane is 0.9 MB, beyond the L2 of small cores).
// Kernels: row pointers, digits as branch-free comparison masks, 16 pixels
// per step with OpenCV's universal intrinsics (the colour classifier also
// in AVX2, on planes deinterleaved once per row); the last columns of a row
// take one more step overlapping the previous one, and only rows too short
// for a step use the scalar loop (which follows the reference's rules).
#include "raven/features/contrast_features.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/features/colour_classifier.h"
#include "raven/features/contrast_internal.h"
#include "raven/features/horizontal_blur.h"
#include "raven/features/row_kernels.h"
#include "raven/core/bgr_planes_avx2.h"
#include "raven/core/cpu_features.h"
#include "raven/core/supplementary_gray.h"

namespace raven {
namespace {

using contrast_internal::CheckImageOrThrow;
using contrast_internal::CheckOptionsOrThrow;
using features_internal::HorizontalBinomialBlurRow;
using ::raven::SupplementaryGrayRow;

// Appends (x0 + bit, y) for every set bit of mask, in increasing x.
inline void AppendPoints(unsigned mask, int x0, int y, std::vector<cv::Point>& points) {
  for (; mask != 0; mask &= mask - 1) points.emplace_back(x0 + std::countr_zero(mask), y);
}

// ---- Schemes (a), (c), (d): the gray-level classifier ----

// One interior row y: classes of columns 1..cols-2 into `classes` (the
// caller clears the border) and the kept pixels appended to `points`.
// kHalf: keep only pixels whose right neighbour differs (schemes c, d),
// else every valid class (scheme a).
template <bool kHalf>
void ClassifyGrayRow(const uint8_t* up, const uint8_t* mid, const uint8_t* down, int cols, int y,
                     int threshold, uint8_t* classes, std::vector<cv::Point>& points) {
  int x = 1;
#if CV_SIMD128
  // Digits as comparison masks (0xFF or 0). Saturating c + T and c - T give
  // the exact rule: where c + T > 255 no n exceeds it, where c - T < 0 no n
  // is below it. The class is 40 + sum(+w for lighter, -w for darker) with
  // the digit weights w = 27, 9, 3, 1; the positive and negative parts are
  // summed separately (<= 80 and <= 40), so no lane wraps or saturates.
  const cv::v_uint8x16 t_threshold = cv::v_setall_u8(static_cast<uint8_t>(threshold));
  const cv::v_uint8x16 w27 = cv::v_setall_u8(27), w9 = cv::v_setall_u8(9), w3 = cv::v_setall_u8(3),
                       w1 = cv::v_setall_u8(1), homogeneous = cv::v_setall_u8(kHomogeneousClass);
  // One step of 16 pixels at x; lanes below first_new were done by the
  // previous step (only the last, overlapping step has any).
  const auto step = [&](int x0, int first_new) {
    const cv::v_uint8x16 c = cv::v_load(mid + x0);
    const cv::v_uint8x16 hi = c + t_threshold;  // saturating
    const cv::v_uint8x16 lo = c - t_threshold;  // saturating
    const cv::v_uint8x16 t = cv::v_load(up + x0), b = cv::v_load(down + x0);
    const cv::v_uint8x16 l = cv::v_load(mid + x0 - 1), r = cv::v_load(mid + x0 + 1);
    const cv::v_uint8x16 t_light = t > hi, t_dark = t < lo;
    const cv::v_uint8x16 b_light = b > hi, b_dark = b < lo;
    const cv::v_uint8x16 l_light = l > hi, l_dark = l < lo;
    const cv::v_uint8x16 r_light = r > hi, r_dark = r < lo;
    const cv::v_uint8x16 positive =
        homogeneous + (t_light & w27) + (b_light & w9) + (l_light & w3) + (r_light & w1);
    const cv::v_uint8x16 negative = (t_dark & w27) + (b_dark & w9) + (l_dark & w3) + (r_dark & w1);
    const cv::v_uint8x16 contrast_class = positive - negative;
    // Valid (A.2) <=> a vertical edge touches the pixel: left or right differs.
    const cv::v_uint8x16 keep = kHalf ? (r_light | r_dark) : (l_light | l_dark | r_light | r_dark);
    // kNoFeature is 0xFF: the class where kept, all ones elsewhere.
    cv::v_store(classes + x0, contrast_class | ~keep);
    AppendPoints(static_cast<unsigned>(cv::v_signmask(keep)) >> first_new << first_new, x0, y, points);
  };
  for (; x + 16 + 1 <= cols; x += 16) step(x, 0);
  // The remaining columns: one more step ending at cols - 2, overlapping
  // the previous one (rewriting its classes is harmless; its points are
  // masked off), instead of a slow scalar tail.
  if (x > 1 && x + 1 < cols) {
    const int last = cols - 17;
    step(last, x - last);
    x = cols - 1;
  }
#endif
  for (; x + 1 < cols; ++x) {
    const int c = mid[x];
    const int contrast_class =
        ContrastClassOf(GrayContrastDigit(c, up[x], threshold), GrayContrastDigit(c, down[x], threshold),
                        GrayContrastDigit(c, mid[x - 1], threshold), GrayContrastDigit(c, mid[x + 1], threshold));
    const bool keep = kHalf ? DigitsOfContrastClass(contrast_class).right != kDigitSame
                            : IsValidContrastClass(contrast_class);
    classes[x] = keep ? static_cast<uint8_t>(contrast_class) : kNoFeature;
    if (keep) points.emplace_back(x, y);
  }
}

// Classifies rows 1..rows-2 of an image given row by row: row_of(y) returns
// row y (called once per row, in order; the pointer must stay valid until
// row_of(y + 3) is called - a three-row ring suffices).
template <bool kHalf, class RowOf>
void ClassifyGrayStream(int rows, int cols, int threshold, RowOf&& row_of, FeatureSet& out) {
  const uint8_t* up = row_of(0);
  const uint8_t* mid = row_of(1);
  for (int y = 1; y + 1 < rows; ++y) {
    const uint8_t* down = row_of(y + 1);
    ClassifyGrayRow<kHalf>(up, mid, down, cols, y, threshold, out.classes.ptr<uint8_t>(y), out.points);
    up = mid;
    mid = down;
  }
}

// Schemes (a), (c), (d). bgr (CV_8UC3) or gray (CV_8UC1): exactly one is
// non-null; from BGR the supplementary gray is formed row by row.
void ExtractGrayLevel(const cv::Mat* bgr, const cv::Mat* gray, const ContrastOptions& options,
                      FeatureSet& out, ContrastWorkspace& workspace) {
  const cv::Size size = bgr != nullptr ? bgr->size() : gray->size();
  contrast_internal::PrepareFeatureSet(size, out);
  contrast_internal::ClearBorder(out);
  if (size.height < 3 || size.width < 3) return;  // no pixel has four neighbours
  const int cols = size.width;
  const int blur_width =
      options.scheme == ContrastScheme::kBlurredHalfContrast ? options.blur_width : 1;
  // resize() keeps the capacity: no allocation once warm.
  workspace.ring.resize(3 * static_cast<size_t>(cols));
  workspace.gray_row.resize(static_cast<size_t>(cols));
  uint8_t* const ring = workspace.ring.data();
  uint8_t* const gray_row = workspace.gray_row.data();
  const auto slot = [&](int y) { return ring + static_cast<size_t>(y % 3) * static_cast<size_t>(cols); };
  const auto row_of = [&](int y) -> const uint8_t* {
    if (bgr != nullptr) {
      if (blur_width == 1) {
        SupplementaryGrayRow(bgr->ptr<uint8_t>(y), slot(y), cols);
      } else {
        SupplementaryGrayRow(bgr->ptr<uint8_t>(y), gray_row, cols);
        HorizontalBinomialBlurRow(gray_row, slot(y), cols, blur_width);
      }
      return slot(y);
    }
    if (blur_width == 1) return gray->ptr<uint8_t>(y);  // classify the caller's rows in place
    HorizontalBinomialBlurRow(gray->ptr<uint8_t>(y), slot(y), cols, blur_width);
    return slot(y);
  };
  if (options.scheme == ContrastScheme::kFullContrast)
    ClassifyGrayStream<false>(size.height, cols, options.contrast_threshold, row_of, out);
  else
    ClassifyGrayStream<true>(size.height, cols, options.contrast_threshold, row_of, out);
}

// ---- Scheme (b), the colour classifier (colour_classifier.h) ----

// (s + 3) / 6 as the high half of (s + 3) * 10923 for s = floor(sqrt(4 D))
// <= 721: the rounding step of PixelDullness as one 16-bit multiply.
constexpr int kSixthMultiplier = 10923;
static_assert([] {
  for (int s = 0; s <= 721; ++s)
    if (((s + 3) * kSixthMultiplier) >> 16 != (s + 3) / 6) return false;
  return true;
}(), "the multiply-shift must equal the division by 6 over the whole range");

// B + G + R and PixelDullness of one row.
void ColourRow(const uint8_t* bgr, int cols, uint16_t* sum, uint8_t* dullness) {
  int x = 0;
#if CV_SIMD128
  const cv::v_uint16x8 three = cv::v_setall_u16(3), sixth = cv::v_setall_u16(kSixthMultiplier);
  for (; x + 16 <= cols; x += 16) {
    cv::v_uint8x16 b, g, r;
    cv::v_load_deinterleave(bgr + 3 * x, b, g, r);
    cv::v_uint16x8 b16[2], g16[2], r16[2];
    cv::v_expand(b, b16[0], b16[1]);
    cv::v_expand(g, g16[0], g16[1]);
    cv::v_expand(r, r16[0], r16[1]);
    cv::v_uint16x8 dull16[2];
    for (int h = 0; h < 2; ++h) {
      const cv::v_uint16x8 s16 = b16[h] + g16[h] + r16[h];  // <= 765
      cv::v_store(sum + x + 8 * h, s16);
      // Squares fit 16 bits (<= 65025); their sum Q and S^2 need 32.
      cv::v_uint32x4 bb[2], gg[2], rr[2], ss[2];
      cv::v_expand(cv::v_mul_wrap(b16[h], b16[h]), bb[0], bb[1]);
      cv::v_expand(cv::v_mul_wrap(g16[h], g16[h]), gg[0], gg[1]);
      cv::v_expand(cv::v_mul_wrap(r16[h], r16[h]), rr[0], rr[1]);
      cv::v_mul_expand(s16, s16, ss[0], ss[1]);
      cv::v_int32x4 root[2];
      for (int q = 0; q < 2; ++q) {
        // 4 D = 4 (3 Q - S^2) in [0, 520200]: exact in 32 bits and in float.
        const cv::v_uint32x4 sum_sq = bb[q] + gg[q] + rr[q];
        const cv::v_uint32x4 four_d = cv::v_shl<2>(sum_sq + sum_sq + sum_sq - ss[q]);
        // IntegerSqrt: the truncated float root (the same IEEE operations).
        root[q] = cv::v_trunc(cv::v_sqrt(cv::v_cvt_f32(cv::v_reinterpret_as_s32(four_d))));
      }
      dull16[h] = cv::v_mul_hi(cv::v_pack_u(root[0], root[1]) + three, sixth);
    }
    cv::v_store(dullness + x, cv::v_pack(dull16[0], dull16[1]));
  }
#endif
  for (; x < cols; ++x) {
    const int b = bgr[3 * x], g = bgr[3 * x + 1], r = bgr[3 * x + 2];
    sum[x] = static_cast<uint16_t>(b + g + r);
    dullness[x] = static_cast<uint8_t>(PixelDullness(b, g, r));
  }
}

// Rows y - 1, y, y + 1 of the image and of its sum and dullness.
struct ColourRows {
  const uint8_t *bgr_up, *bgr, *bgr_down;
  const uint16_t *sum_up, *sum, *sum_down;
  const uint8_t *dull_up, *dull, *dull_down;
};

#if CV_SIMD128
// 16 pixels, deinterleaved.
struct Pixels16 {
  cv::v_uint8x16 b, g, r;
  explicit Pixels16(const uint8_t* bgr) { cv::v_load_deinterleave(bgr, b, g, r); }
};

// Squared eq. 3-1 distances of 16 pixel pairs, saturated at 65535, as two
// 8-lane halves: |difference| per channel (8 bits), squared in 16 bits
// (<= 65025), summed with saturating adds, so each lane is min(d^2, 65535).
inline void DistancesSaturated(const Pixels16& a, const Pixels16& b, cv::v_uint16x8& lo, cv::v_uint16x8& hi) {
  cv::v_uint16x8 d0[2], d1[2], d2[2];
  cv::v_expand(cv::v_absdiff(a.b, b.b), d0[0], d0[1]);
  cv::v_expand(cv::v_absdiff(a.g, b.g), d1[0], d1[1]);
  cv::v_expand(cv::v_absdiff(a.r, b.r), d2[0], d2[1]);
  lo = cv::v_mul_wrap(d0[0], d0[0]) + cv::v_mul_wrap(d1[0], d1[0]) + cv::v_mul_wrap(d2[0], d2[0]);
  hi = cv::v_mul_wrap(d0[1], d0[1]) + cv::v_mul_wrap(d1[1], d1[1]) + cv::v_mul_wrap(d2[1], d2[1]);
}

// The digit masks of one neighbour for 8 pixels (ColourContrastDigit as
// masks): lighter (digit 2) and darker (digit 0); neither = alike (1).
struct DigitMasks {
  cv::v_uint16x8 lighter, darker;
};
inline DigitMasks ColourDigitMasks(const cv::v_uint16x8& distance, const cv::v_uint16x8& likeness,
                                   const cv::v_int16x8& centre_sum, const cv::v_int16x8& centre_dull,
                                   const cv::v_int16x8& neighbour_sum, const cv::v_int16x8& neighbour_dull,
                                   const cv::v_int16x8& margin) {
  // d^2 <= limit  <=>  the saturating difference d^2 - limit is 0 (the
  // 16-bit d^2 needs an unsigned compare, which SSE2 lacks).
  const cv::v_uint16x8 alike = (distance - likeness) == cv::v_setzero_u16();
  // Sums (<= 765), dullness (<= 120) and dullness + margin (<= 375) fit
  // signed 16 bits, whose compares are single instructions.
  const cv::v_int16x8 duller = (neighbour_dull + margin) < centre_dull;
  const cv::v_int16x8 more_colourful = neighbour_dull > (centre_dull + margin);
  const cv::v_int16x8 darker_intensity = neighbour_sum < centre_sum;
  const cv::v_uint16x8 lighter = cv::v_reinterpret_as_u16(~duller & (more_colourful | ~darker_intensity));
  return {~alike & lighter, ~(alike | lighter)};
}
#endif

#ifdef RAVEN_HAVE_AVX2_TARGET
// ---- The colour classifier's AVX2 kernels ----
// Each row is deinterleaved once, when its sum and dullness are formed, into
// B, G and R planes that the three rows classified from it read by plain
// loads (the 128-bit kernels above deinterleave the centre and each of its
// four neighbours in every step: five times per row read). 16 pixels a
// step in 16-bit lanes, the same integer operations as those kernels, so
// the same classes bit for bit.

// One row's planes (ColourRowAvx2 writes them; ClassifyColourRowAvx2 reads
// three rows of them).
struct ColourPlanes {
  uint8_t *b, *g, *r;
};

// floor(sqrt(4 D)), D = 3 Q - S^2 (PixelDullness before its rounding), of
// the 8 pixels in the low bytes of b8, g8, r8, in 32-bit lanes: 4 D in
// [0, 520200] is exact in 32 bits and in float, and the root is
// IntegerSqrt's truncated float root (the same IEEE operations).
RAVEN_TARGET_AVX2 inline __m256i FourSpreadRoot8(__m128i b8, __m128i g8, __m128i r8) {
  const __m256i b = _mm256_cvtepu8_epi32(b8), g = _mm256_cvtepu8_epi32(g8), r = _mm256_cvtepu8_epi32(r8);
  const __m256i s = _mm256_add_epi32(_mm256_add_epi32(b, g), r);
  const __m256i q =
      _mm256_add_epi32(_mm256_add_epi32(_mm256_mullo_epi32(b, b), _mm256_mullo_epi32(g, g)), _mm256_mullo_epi32(r, r));
  const __m256i four_d =
      _mm256_slli_epi32(_mm256_sub_epi32(_mm256_add_epi32(_mm256_add_epi32(q, q), q), _mm256_mullo_epi32(s, s)), 2);
  return _mm256_cvttps_epi32(_mm256_sqrt_ps(_mm256_cvtepi32_ps(four_d)));
}

// B + G + R, PixelDullness and the planes of one row.
RAVEN_TARGET_AVX2 void ColourRowAvx2(const uint8_t* bgr, int cols, uint16_t* sum, uint8_t* dullness,
                                     const ColourPlanes& planes) {
  const __m256i three = _mm256_set1_epi16(3), sixth = _mm256_set1_epi16(kSixthMultiplier);
  int x = 0;
  for (; x + 16 <= cols; x += 16) {
    const BgrBlock16 block = LoadBgrBlock16(bgr + 3 * x);
    const __m128i b8 = BgrPlane8(block, 0), g8 = BgrPlane8(block, 1), r8 = BgrPlane8(block, 2);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(planes.b + x), b8);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(planes.g + x), g8);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(planes.r + x), r8);
    const __m256i s16 = _mm256_add_epi16(_mm256_add_epi16(_mm256_cvtepu8_epi16(b8), _mm256_cvtepu8_epi16(g8)),
                                         _mm256_cvtepu8_epi16(r8));  // <= 765
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(sum + x), s16);
    // The packs interleave the two halves' 128-bit lanes: put them back in order.
    const __m256i roots = _mm256_permute4x64_epi64(
        _mm256_packus_epi32(FourSpreadRoot8(b8, g8, r8), FourSpreadRoot8(_mm_srli_si128(b8, 8), _mm_srli_si128(g8, 8),
                                                                          _mm_srli_si128(r8, 8))),
        0xD8);
    const __m256i dull16 = _mm256_mulhi_epu16(_mm256_add_epi16(roots, three), sixth);  // <= 120
    _mm_storeu_si128(reinterpret_cast<__m128i*>(dullness + x),
                     _mm_packus_epi16(_mm256_castsi256_si128(dull16), _mm256_extracti128_si256(dull16, 1)));
  }
  for (; x < cols; ++x) {
    const int b = bgr[3 * x], g = bgr[3 * x + 1], r = bgr[3 * x + 2];
    planes.b[x] = static_cast<uint8_t>(b);
    planes.g[x] = static_cast<uint8_t>(g);
    planes.r[x] = static_cast<uint8_t>(r);
    sum[x] = static_cast<uint16_t>(b + g + r);
    dullness[x] = static_cast<uint8_t>(PixelDullness(b, g, r));
  }
}

// 16 bytes at p in 16-bit lanes.
RAVEN_TARGET_AVX2 inline __m256i Load16Lanes(const uint8_t* p) {
  return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}

// The planes of 16 pixels in 16-bit lanes.
struct Planes16 {
  __m256i b, g, r;
};
RAVEN_TARGET_AVX2 inline Planes16 LoadPlanes16(const ColourPlanes& p, int x) {
  return {Load16Lanes(p.b + x), Load16Lanes(p.g + x), Load16Lanes(p.r + x)};
}

// Squared eq. 3-1 distances of 16 pixel pairs, saturated at 65535: each
// channel's difference squared exactly in 16 bits (<= 65025), summed with
// saturating adds (DistancesSaturated's lanes).
RAVEN_TARGET_AVX2 inline __m256i SquaredDifference16(__m256i a, __m256i b) {
  const __m256i d = _mm256_sub_epi16(a, b);
  return _mm256_mullo_epi16(d, d);
}
RAVEN_TARGET_AVX2 inline __m256i DistancesSaturatedAvx2(const Planes16& a, const Planes16& n) {
  return _mm256_adds_epu16(_mm256_adds_epu16(SquaredDifference16(a.b, n.b), SquaredDifference16(a.g, n.g)),
                           SquaredDifference16(a.r, n.r));
}

// ColourDigitMasks in 16 lanes: lighter (digit 2) and darker (digit 0).
struct DigitMasks16 {
  __m256i lighter, darker;
};
RAVEN_TARGET_AVX2 inline DigitMasks16 ColourDigitMasksAvx2(__m256i distance, __m256i likeness, __m256i centre_sum,
                                                          __m256i centre_dull, __m256i neighbour_sum,
                                                          __m256i neighbour_dull, __m256i margin) {
  const __m256i ones = _mm256_set1_epi16(-1);
  const __m256i alike = _mm256_cmpeq_epi16(_mm256_subs_epu16(distance, likeness), _mm256_setzero_si256());
  const __m256i duller = _mm256_cmpgt_epi16(centre_dull, _mm256_add_epi16(neighbour_dull, margin));
  const __m256i more_colourful = _mm256_cmpgt_epi16(neighbour_dull, _mm256_add_epi16(centre_dull, margin));
  const __m256i darker_intensity = _mm256_cmpgt_epi16(centre_sum, neighbour_sum);
  const __m256i lighter =
      _mm256_andnot_si256(duller, _mm256_or_si256(more_colourful, _mm256_xor_si256(darker_intensity, ones)));
  return {_mm256_andnot_si256(alike, lighter), _mm256_xor_si256(_mm256_or_si256(alike, lighter), ones)};
}

// The three rows' planes, sums and dullness.
struct ColourPlaneRows {
  ColourPlanes up, mid, down;
  const uint16_t *sum_up, *sum, *sum_down;
  const uint8_t *dull_up, *dull, *dull_down;
};

// The classifier's constants in 16-bit lanes.
struct ColourLimits16 {
  __m256i gray_dullness, gray_like, colour_like, margin;
};

// The digit masks of one neighbour (planes n, sums and dullness at n_sum,
// n_dull) of 16 centre pixels.
RAVEN_TARGET_AVX2 inline DigitMasks16 NeighbourDigitsAvx2(const Planes16& centre, __m256i like, __m256i centre_sum,
                                                         __m256i centre_dull, const Planes16& n,
                                                         const uint16_t* n_sum, const uint8_t* n_dull,
                                                         __m256i margin) {
  return ColourDigitMasksAvx2(DistancesSaturatedAvx2(centre, n), like, centre_sum, centre_dull,
                              _mm256_loadu_si256(reinterpret_cast<const __m256i*>(n_sum)), Load16Lanes(n_dull),
                              margin);
}

// The digit weights of four neighbours' masks: 27 m27 + 9 m9 + 3 m3 + m1.
RAVEN_TARGET_AVX2 inline __m256i DigitWeights(__m256i m27, __m256i m9, __m256i m3, __m256i m1) {
  return _mm256_add_epi16(
      _mm256_add_epi16(_mm256_and_si256(m27, _mm256_set1_epi16(27)), _mm256_and_si256(m9, _mm256_set1_epi16(9))),
      _mm256_add_epi16(_mm256_and_si256(m3, _mm256_set1_epi16(3)), _mm256_and_si256(m1, _mm256_set1_epi16(1))));
}

// One step: the classes of the 16 pixels at x0 of row y and, of those at
// lanes first_new and on, the points (the last, overlapping step of a row
// has lanes the previous step did).
RAVEN_TARGET_AVX2 inline void ClassifyColourStepAvx2(const ColourPlaneRows& rows, const ColourLimits16& limits,
                                                     int x0, int first_new, int y, uint8_t* classes,
                                                     std::vector<cv::Point>& points) {
  const Planes16 centre = LoadPlanes16(rows.mid, x0);
  const __m256i sum_c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rows.sum + x0));
  const __m256i dull_c = Load16Lanes(rows.dull + x0);
  // A.4: the likeness threshold the centre's grayness selects.
  const __m256i like =
      _mm256_blendv_epi8(limits.gray_like, limits.colour_like, _mm256_cmpgt_epi16(dull_c, limits.gray_dullness));
  const DigitMasks16 t = NeighbourDigitsAvx2(centre, like, sum_c, dull_c, LoadPlanes16(rows.up, x0),
                                             rows.sum_up + x0, rows.dull_up + x0, limits.margin);
  const DigitMasks16 b = NeighbourDigitsAvx2(centre, like, sum_c, dull_c, LoadPlanes16(rows.down, x0),
                                             rows.sum_down + x0, rows.dull_down + x0, limits.margin);
  const DigitMasks16 l = NeighbourDigitsAvx2(centre, like, sum_c, dull_c, LoadPlanes16(rows.mid, x0 - 1),
                                             rows.sum + x0 - 1, rows.dull + x0 - 1, limits.margin);
  const DigitMasks16 r = NeighbourDigitsAvx2(centre, like, sum_c, dull_c, LoadPlanes16(rows.mid, x0 + 1),
                                             rows.sum + x0 + 1, rows.dull + x0 + 1, limits.margin);
  // As in the 128-bit kernel: 40 + lighter weights - darker weights.
  const __m256i contrast_class =
      _mm256_sub_epi16(_mm256_add_epi16(_mm256_set1_epi16(kHomogeneousClass),
                                        DigitWeights(t.lighter, b.lighter, l.lighter, r.lighter)),
                       DigitWeights(t.darker, b.darker, l.darker, r.darker));
  const __m256i keep = _mm256_or_si256(_mm256_or_si256(l.lighter, l.darker), _mm256_or_si256(r.lighter, r.darker));
  // Not kept: all ones, which the signed pack turns into kNoFeature (0xFF).
  const __m256i out = _mm256_or_si256(contrast_class, _mm256_xor_si256(keep, _mm256_set1_epi16(-1)));
  _mm_storeu_si128(reinterpret_cast<__m128i*>(classes + x0),
                   _mm_packs_epi16(_mm256_castsi256_si128(out), _mm256_extracti128_si256(out, 1)));
  const unsigned kept = static_cast<unsigned>(
      _mm_movemask_epi8(_mm_packs_epi16(_mm256_castsi256_si128(keep), _mm256_extracti128_si256(keep, 1))));
  AppendPoints(kept >> first_new << first_new, x0, y, points);
}

// ClassifyColourRow's vector part for one row; returns the first column
// left to the scalar loop. Limits below the 16-bit saturation only.
RAVEN_TARGET_AVX2 int ClassifyColourRowAvx2(const ColourPlaneRows& rows, int cols, int y,
                                            const ColourClassifierLimits& limits, uint8_t* classes,
                                            std::vector<cv::Point>& points) {
  const ColourLimits16 limits16{_mm256_set1_epi16(static_cast<int16_t>(limits.gray_dullness)),
                                _mm256_set1_epi16(static_cast<int16_t>(limits.gray_likeness_squared)),
                                _mm256_set1_epi16(static_cast<int16_t>(limits.colour_likeness_squared)),
                                _mm256_set1_epi16(static_cast<int16_t>(limits.dullness_margin))};
  int x = 1;
  for (; x + 16 + 1 <= cols; x += 16) ClassifyColourStepAvx2(rows, limits16, x, 0, y, classes, points);
  // The remaining columns: one overlapping step ending at cols - 2.
  if (x > 1 && x + 1 < cols) {
    const int last = cols - 17;
    ClassifyColourStepAvx2(rows, limits16, last, x - last, y, classes, points);
    x = cols - 1;
  }
  return x;
}
#endif

// One interior row of the colour classifier, columns first_x..cols-2 (the
// 128-bit kernel only from column 1; a later first_x: the columns the AVX2
// kernel left).
void ClassifyColourRow(const ColourRows& rows, int cols, int y, const ColourClassifierLimits& limits,
                       uint8_t* classes, std::vector<cv::Point>& points, int first_x = 1) {
  int x = first_x;
#if CV_SIMD128
  if (x == 1 && limits.SaturatedLanesExact()) {
    const cv::v_int16x8 gray_dullness = cv::v_setall_s16(static_cast<int16_t>(limits.gray_dullness));
    const cv::v_uint16x8 gray_like = cv::v_setall_u16(static_cast<uint16_t>(limits.gray_likeness_squared));
    const cv::v_uint16x8 colour_like = cv::v_setall_u16(static_cast<uint16_t>(limits.colour_likeness_squared));
    const cv::v_int16x8 margin = cv::v_setall_s16(static_cast<int16_t>(limits.dullness_margin));
    const cv::v_uint16x8 w27 = cv::v_setall_u16(27), w9 = cv::v_setall_u16(9), w3 = cv::v_setall_u16(3),
                         w1 = cv::v_setall_u16(1), homogeneous = cv::v_setall_u16(kHomogeneousClass);
    const auto step = [&](int x0, int first_new) {
      cv::v_uint16x8 d_up[2], d_down[2], d_left[2], d_right[2];
      const Pixels16 centre(rows.bgr + 3 * x0);
      DistancesSaturated(centre, Pixels16(rows.bgr_up + 3 * x0), d_up[0], d_up[1]);
      DistancesSaturated(centre, Pixels16(rows.bgr_down + 3 * x0), d_down[0], d_down[1]);
      DistancesSaturated(centre, Pixels16(rows.bgr + 3 * x0 - 3), d_left[0], d_left[1]);
      DistancesSaturated(centre, Pixels16(rows.bgr + 3 * x0 + 3), d_right[0], d_right[1]);
      cv::v_uint16x8 dull_c[2], dull_u[2], dull_d[2], dull_l[2], dull_r[2];
      cv::v_expand(cv::v_load(rows.dull + x0), dull_c[0], dull_c[1]);
      cv::v_expand(cv::v_load(rows.dull_up + x0), dull_u[0], dull_u[1]);
      cv::v_expand(cv::v_load(rows.dull_down + x0), dull_d[0], dull_d[1]);
      cv::v_expand(cv::v_load(rows.dull + x0 - 1), dull_l[0], dull_l[1]);
      cv::v_expand(cv::v_load(rows.dull + x0 + 1), dull_r[0], dull_r[1]);
      cv::v_uint16x8 out[2], keep[2];
      for (int h = 0; h < 2; ++h) {
        const int xh = x0 + 8 * h;
        const auto s16 = [](const cv::v_uint16x8& v) { return cv::v_reinterpret_as_s16(v); };
        const auto sum_at = [](const uint16_t* p) { return cv::v_reinterpret_as_s16(cv::v_load(p)); };
        const cv::v_int16x8 sum_c = sum_at(rows.sum + xh), dc = s16(dull_c[h]);
        // A.4: the likeness threshold the centre's grayness selects.
        const cv::v_uint16x8 like =
            cv::v_select(cv::v_reinterpret_as_u16(dc <= gray_dullness), gray_like, colour_like);
        const DigitMasks t = ColourDigitMasks(d_up[h], like, sum_c, dc, sum_at(rows.sum_up + xh), s16(dull_u[h]), margin);
        const DigitMasks b =
            ColourDigitMasks(d_down[h], like, sum_c, dc, sum_at(rows.sum_down + xh), s16(dull_d[h]), margin);
        const DigitMasks l =
            ColourDigitMasks(d_left[h], like, sum_c, dc, sum_at(rows.sum + xh - 1), s16(dull_l[h]), margin);
        const DigitMasks r =
            ColourDigitMasks(d_right[h], like, sum_c, dc, sum_at(rows.sum + xh + 1), s16(dull_r[h]), margin);
        // As in the gray kernel: 40 + lighter weights - darker weights.
        const cv::v_uint16x8 positive =
            homogeneous + (t.lighter & w27) + (b.lighter & w9) + (l.lighter & w3) + (r.lighter & w1);
        const cv::v_uint16x8 negative = (t.darker & w27) + (b.darker & w9) + (l.darker & w3) + (r.darker & w1);
        keep[h] = l.lighter | l.darker | r.lighter | r.darker;  // the 72 valid classes
        out[h] = (positive - negative) | ~keep[h];              // 0xFFFF packs to kNoFeature
      }
      cv::v_store(classes + x0, cv::v_pack(out[0], out[1]));
      AppendPoints(static_cast<unsigned>(cv::v_signmask(cv::v_pack(keep[0], keep[1]))) >> first_new << first_new,
                   x0, y, points);
    };
    for (; x + 16 + 1 <= cols; x += 16) step(x, 0);
    // The remaining columns: one overlapping step ending at cols - 2 (see
    // ClassifyGrayRow).
    if (x > 1 && x + 1 < cols) {
      const int last = cols - 17;
      step(last, x - last);
      x = cols - 1;
    }
  }
#endif
  for (; x + 1 < cols; ++x) {
    const uint8_t* c = rows.bgr + 3 * x;
    const int cs = rows.sum[x], cd = rows.dull[x];
    const auto digit = [&](const uint8_t* n, int n_sum, int n_dull) {
      return ColourContrastDigit(cs, cd, n_sum, n_dull, ColourDistanceSquared(c[0], c[1], c[2], n[0], n[1], n[2]),
                                 limits);
    };
    const int top = digit(rows.bgr_up + 3 * x, rows.sum_up[x], rows.dull_up[x]);
    const int bottom = digit(rows.bgr_down + 3 * x, rows.sum_down[x], rows.dull_down[x]);
    const int left = digit(c - 3, rows.sum[x - 1], rows.dull[x - 1]);
    const int right = digit(c + 3, rows.sum[x + 1], rows.dull[x + 1]);
    const bool keep = left != kDigitSame || right != kDigitSame;  // the 72 valid classes
    classes[x] = keep ? static_cast<uint8_t>(ContrastClassOf(top, bottom, left, right)) : kNoFeature;
    if (keep) points.emplace_back(x, y);
  }
}

void ExtractColour(const cv::Mat& bgr, const ContrastOptions& options, FeatureSet& out,
                   ContrastWorkspace& workspace) {
  contrast_internal::PrepareFeatureSet(bgr.size(), out);
  contrast_internal::ClearBorder(out);
  if (bgr.rows < 3 || bgr.cols < 3) return;
  const ColourClassifierLimits limits = ColourClassifierLimits::FromOptions(options);
  const int cols = bgr.cols;
  const size_t stride = static_cast<size_t>(cols);
  workspace.sum_ring.resize(3 * stride);
  workspace.dullness_ring.resize(3 * stride);
  uint16_t* const sums = workspace.sum_ring.data();
  uint8_t* const dulls = workspace.dullness_ring.data();
  const auto sum_row = [&](int y) { return sums + static_cast<size_t>(y % 3) * stride; };
  const auto dull_row = [&](int y) { return dulls + static_cast<size_t>(y % 3) * stride; };
  // Rows y - 1, y, y + 1 of the image and of its sums and dullness.
  const auto colour_rows = [&](int y) {
    return ColourRows{bgr.ptr<uint8_t>(y - 1), bgr.ptr<uint8_t>(y), bgr.ptr<uint8_t>(y + 1),
                      sum_row(y - 1),          sum_row(y),          sum_row(y + 1),
                      dull_row(y - 1),         dull_row(y),         dull_row(y + 1)};
  };
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (options.use_avx2 && limits.SaturatedLanesExact() && CpuHasAvx2Fma()) {
    workspace.plane_ring.resize(9 * stride);
    const auto planes = [&](int y) {
      uint8_t* p = workspace.plane_ring.data() + static_cast<size_t>(y % 3) * 3 * stride;
      return ColourPlanes{p, p + stride, p + 2 * stride};
    };
    ColourRowAvx2(bgr.ptr<uint8_t>(0), cols, sum_row(0), dull_row(0), planes(0));
    ColourRowAvx2(bgr.ptr<uint8_t>(1), cols, sum_row(1), dull_row(1), planes(1));
    for (int y = 1; y + 1 < bgr.rows; ++y) {
      ColourRowAvx2(bgr.ptr<uint8_t>(y + 1), cols, sum_row(y + 1), dull_row(y + 1), planes(y + 1));
      const ColourPlaneRows plane_rows{planes(y - 1),  planes(y),       planes(y + 1),
                                       sum_row(y - 1), sum_row(y),      sum_row(y + 1),
                                       dull_row(y - 1), dull_row(y),    dull_row(y + 1)};
      uint8_t* classes = out.classes.ptr<uint8_t>(y);
      const int x = ClassifyColourRowAvx2(plane_rows, cols, y, limits, classes, out.points);
      // Rows too short for a step: the scalar loop.
      if (x + 1 < cols) ClassifyColourRow(colour_rows(y), cols, y, limits, classes, out.points, x);
    }
    return;
  }
#endif
  ColourRow(bgr.ptr<uint8_t>(0), cols, sum_row(0), dull_row(0));
  ColourRow(bgr.ptr<uint8_t>(1), cols, sum_row(1), dull_row(1));
  for (int y = 1; y + 1 < bgr.rows; ++y) {
    ColourRow(bgr.ptr<uint8_t>(y + 1), cols, sum_row(y + 1), dull_row(y + 1));
    ClassifyColourRow(colour_rows(y), cols, y, limits, out.classes.ptr<uint8_t>(y), out.points);
  }
}

}  // namespace

ContrastResult ExtractContrastFeatures(const cv::Mat& bgr, const ContrastOptions& options,
                                       FeatureSet& out, ContrastWorkspace& workspace) {
  constexpr const char* kFunction = "ExtractContrastFeatures";
  CheckOptionsOrThrow(options, kFunction);
  CheckImageOrThrow(bgr, CV_8UC3, out, kFunction);
  if (options.scheme == ContrastScheme::kColourContrast)
    ExtractColour(bgr, options, out, workspace);
  else
    ExtractGrayLevel(&bgr, nullptr, options, out, workspace);
  return contrast_internal::MakeResult(out, options);
}

ContrastResult ExtractContrastFeaturesFromGray(const cv::Mat& gray, const ContrastOptions& options,
                                               FeatureSet& out, ContrastWorkspace& workspace) {
  constexpr const char* kFunction = "ExtractContrastFeaturesFromGray";
  CheckOptionsOrThrow(options, kFunction);
  if (options.scheme == ContrastScheme::kColourContrast)
    throw std::invalid_argument(std::string(kFunction) +
                                ": the colour contrast scheme needs the colour image, not a grayscale");
  CheckImageOrThrow(gray, CV_8UC1, out, kFunction);
  ExtractGrayLevel(nullptr, &gray, options, out, workspace);
  return contrast_internal::MakeResult(out, options);
}

}  // namespace raven
