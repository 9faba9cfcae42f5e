#include "raven/band/colour_band.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/core/cpu_features.h"

#ifdef RAVEN_HAVE_AVX2_TARGET
#include <immintrin.h>
#endif

namespace raven {
namespace {

void CheckImageAndRect(const cv::Mat& image, const cv::Rect& rect, const char* what) {
  if (image.type() != CV_8UC3)
    throw std::invalid_argument(std::string(what) + ": image must be CV_8UC3");
  if (rect.width <= 0 || rect.height <= 0 || rect.x < 0 || rect.y < 0 ||
      rect.x + rect.width > image.cols || rect.y + rect.height > image.rows)
    throw std::invalid_argument(std::string(what) + ": rectangle outside the image or empty");
}

}  // namespace

void VerticalColourBand(const cv::Mat& image, const cv::Rect& strip, ColourBand& band) {
  CheckImageAndRect(image, strip, "VerticalColourBand");
  band.resize(strip.height);
  const float scale = 1.0f / static_cast<float>(strip.width);
  for (int i = 0; i < strip.height; ++i) {
    const uint8_t* p = image.ptr<uint8_t>(strip.y + i) + 3 * strip.x;
    // Integer sums are exact (<= 2^31 for any strip narrower than 8 M px).
    uint32_t sb = 0, sg = 0, sr = 0;
    for (int c = 0; c < strip.width; ++c, p += 3) {
      sb += p[0];
      sg += p[1];
      sr += p[2];
    }
    band.b[i] = static_cast<float>(sb) * scale;
    band.g[i] = static_cast<float>(sg) * scale;
    band.r[i] = static_cast<float>(sr) * scale;
  }
}

namespace {

#ifdef RAVEN_HAVE_AVX2_TARGET
// The weighted sums of one strip row, 32 interleaved bytes a step: per
// channel, a byte multiply-add against that channel's weights (zero on the
// other channels' bytes) gives 16-bit pair sums (at most 2 x 255 x 64, no
// saturation), added up in 32-bit lanes. `wb`, `wg`, `wr`: the weights per
// byte, `chunks` x 32 of them; `p` readable for as many bytes.
RAVEN_TARGET_AVX2 void WeightedRowSumsAvx2(const uint8_t* p, const uint8_t* wb, const uint8_t* wg,
                                           const uint8_t* wr, int chunks, int64_t out[3]) {
  const __m256i ones = _mm256_set1_epi16(1);
  __m256i sb = _mm256_setzero_si256(), sg = sb, sr = sb;
  for (int t = 0; t < chunks; ++t) {
    const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + 32 * t));
    const __m256i vb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(wb + 32 * t));
    const __m256i vg = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(wg + 32 * t));
    const __m256i vr = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(wr + 32 * t));
    sb = _mm256_add_epi32(sb, _mm256_madd_epi16(_mm256_maddubs_epi16(x, vb), ones));
    sg = _mm256_add_epi32(sg, _mm256_madd_epi16(_mm256_maddubs_epi16(x, vg), ones));
    sr = _mm256_add_epi32(sr, _mm256_madd_epi16(_mm256_maddubs_epi16(x, vr), ones));
  }
  // The three totals at once: pairwise adds leave lane 0 = b, 1 = g, 2 = r
  // of each half.
  const __m256i bg = _mm256_hadd_epi32(sb, sg), rr = _mm256_hadd_epi32(sr, sr);
  const __m256i q = _mm256_hadd_epi32(bg, rr);  // per half: b, g, r, r
  const __m128i s = _mm_add_epi32(_mm256_castsi256_si128(q), _mm256_extracti128_si256(q, 1));
  out[0] = _mm_cvtsi128_si32(s);
  out[1] = _mm_extract_epi32(s, 1);
  out[2] = _mm_extract_epi32(s, 2);
}
#endif

}  // namespace

void WeightedVerticalColourBand(const cv::Mat& image, const cv::Rect& strip,
                                std::span<const uint8_t> weights, ColourBand& band, bool use_avx2) {
  CheckImageAndRect(image, strip, "WeightedVerticalColourBand");
  if (static_cast<int>(weights.size()) != strip.width)
    throw std::invalid_argument("WeightedVerticalColourBand: one weight per column of the strip");
  int64_t weight_sum = 0;
  for (const uint8_t w : weights) {
    if (w > 64) throw std::invalid_argument("WeightedVerticalColourBand: weights must be at most 64");
    weight_sum += w;
  }
  if (weight_sum == 0) throw std::invalid_argument("WeightedVerticalColourBand: all weights zero");
  band.resize(strip.height);
  const float scale = static_cast<float>(1.0 / static_cast<double>(weight_sum));
  const auto store = [&](int i, const int64_t s[3]) {
    band.b[i] = static_cast<float>(s[0]) * scale;
    band.g[i] = static_cast<float>(s[1]) * scale;
    band.r[i] = static_cast<float>(s[2]) * scale;
  };
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (use_avx2 && CpuHasAvx2Fma()) {
    // Per-byte weights of each channel, whole 32-byte chunks (zero past the
    // strip); a row whose last chunk would read past the image is copied
    // into a zero-padded buffer first.
    const int bytes = 3 * strip.width, chunks = (bytes + 31) / 32;
    thread_local std::vector<uint8_t> w3, row;
    w3.assign(static_cast<size_t>(3) * 32 * chunks, 0);
    for (int k = 0; k < strip.width; ++k)
      for (int c = 0; c < 3; ++c) w3[static_cast<size_t>(c) * 32 * chunks + 3 * k + c] = weights[k];
    row.assign(static_cast<size_t>(32) * chunks, 0);
    const uint8_t* const wb = w3.data();
    const uint8_t* const wg = wb + 32 * chunks;
    const uint8_t* const wr = wg + 32 * chunks;
    for (int i = 0; i < strip.height; ++i) {
      const uint8_t* p = image.ptr<uint8_t>(strip.y + i) + 3 * strip.x;
      if (p + 32 * chunks > image.dataend) {
        std::memcpy(row.data(), p, bytes);
        p = row.data();
      }
      int64_t s[3];
      WeightedRowSumsAvx2(p, wb, wg, wr, chunks, s);
      store(i, s);
    }
    return;
  }
#else
  (void)use_avx2;
#endif
  for (int i = 0; i < strip.height; ++i) {
    const uint8_t* p = image.ptr<uint8_t>(strip.y + i) + 3 * strip.x;
    int64_t s[3] = {0, 0, 0};
    for (int k = 0; k < strip.width; ++k, p += 3) {
      s[0] += weights[k] * p[0];
      s[1] += weights[k] * p[1];
      s[2] += weights[k] * p[2];
    }
    store(i, s);
  }
}

void HorizontalColourBand(const cv::Mat& image, const cv::Rect& window, ColourBand& band) {
  CheckImageAndRect(image, window, "HorizontalColourBand");
  band.resize(window.width);
  const int n = 3 * window.width;
  // The column sums, exact: 16-bit partial sums over blocks of at most 257
  // rows (257 * 255 < 2^16), four rows a pass - half the memory traffic of
  // 32-bit sums, and the loops vectorise - then added into 32-bit totals
  // when the window is taller than one block.
  thread_local std::vector<uint16_t> part;
  thread_local std::vector<uint32_t> total;
  part.resize(n);
  constexpr int kBlockRows = 257;
  const bool one_block = window.height <= kBlockRows;
  if (!one_block) total.assign(n, 0u);
  uint16_t* const q = part.data();
  for (int y0 = window.y; y0 < window.y + window.height; y0 += kBlockRows) {
    const int y1 = std::min(window.y + window.height, y0 + kBlockRows);
    std::fill(q, q + n, uint16_t{0});
    int row = y0;
    for (; row + 4 <= y1; row += 4) {
      const uint8_t* p0 = image.ptr<uint8_t>(row) + 3 * window.x;
      const uint8_t* p1 = image.ptr<uint8_t>(row + 1) + 3 * window.x;
      const uint8_t* p2 = image.ptr<uint8_t>(row + 2) + 3 * window.x;
      const uint8_t* p3 = image.ptr<uint8_t>(row + 3) + 3 * window.x;
      for (int k = 0; k < n; ++k)
        q[k] = static_cast<uint16_t>(q[k] + ((p0[k] + p1[k]) + (p2[k] + p3[k])));
    }
    for (; row < y1; ++row) {
      const uint8_t* p = image.ptr<uint8_t>(row) + 3 * window.x;
      for (int k = 0; k < n; ++k) q[k] = static_cast<uint16_t>(q[k] + p[k]);
    }
    if (!one_block)
      for (int k = 0; k < n; ++k) total[k] += q[k];
  }
  const float scale = 1.0f / static_cast<float>(window.height);
  const auto deinterleave = [&](const auto* sums) {
    for (int i = 0; i < window.width; ++i) {
      band.b[i] = static_cast<float>(sums[3 * i + 0]) * scale;
      band.g[i] = static_cast<float>(sums[3 * i + 1]) * scale;
      band.r[i] = static_cast<float>(sums[3 * i + 2]) * scale;
    }
  };
  if (one_block) deinterleave(q); else deinterleave(total.data());
}

void HorizontalColourBandMapped(const cv::Mat& left, const cv::Rect& window,
                                const cv::Matx23d& m, ColourBand& band) {
  if (left.type() != CV_8UC3)
    throw std::invalid_argument("HorizontalColourBandMapped: image must be CV_8UC3");
  if (window.width <= 0 || window.height <= 0 || window.x < 0 || window.y < 0 ||
      window.x + window.width > left.cols || window.y + window.height > left.rows)
    throw std::invalid_argument("HorizontalColourBandMapped: window outside the image or empty");
  band.resize(window.width);
  std::fill(band.b.begin(), band.b.end(), 0.0f);
  std::fill(band.g.begin(), band.g.end(), 0.0f);
  std::fill(band.r.begin(), band.r.end(), 0.0f);
  for (int y = window.y; y < window.y + window.height; ++y) {
    // Along a row of the aligned frame the source point moves by the
    // matrix's first column per pixel.
    double sx = m(0, 0) * window.x + m(0, 1) * y + m(0, 2);
    double sy = m(1, 0) * window.x + m(1, 1) * y + m(1, 2);
    for (int i = 0; i < window.width; ++i, sx += m(0, 0), sy += m(1, 0)) {
      float v[3];
      BilinearColourAt(left, static_cast<float>(sx), static_cast<float>(sy), v);
      band.b[i] += v[0];
      band.g[i] += v[1];
      band.r[i] += v[2];
    }
  }
  const float scale = 1.0f / static_cast<float>(window.height);
  for (int i = 0; i < window.width; ++i) {
    band.b[i] *= scale;
    band.g[i] *= scale;
    band.r[i] *= scale;
  }
}

std::string ColourCrossOptions::Check() const {
  if (max_shift < min_shift) return "max_shift: must be >= min_shift";
  if (min_overlap < 1) return "min_overlap: must be >= 1";
  if (rival_exclusion < 1) return "rival_exclusion: must be >= 1";
  return {};
}

namespace {

// The overlap of band a (na samples) with band b (nb) read at i + shift.
struct Overlap {
  int begin, end;
  int size() const { return std::max(0, end - begin); }
};
Overlap OverlapAt(int na, int nb, int shift) {
  return Overlap{std::max(0, -shift), std::min(na, nb - shift)};
}

// The summation order both implementations share, so that they agree bit
// for bit: four float partial sums, sample j of the overlap into sum j % 4,
// combined as (s0 + s1) + (s2 + s3).
float CombinePartialSums(const float partial[4]) {
  return (partial[0] + partial[1]) + (partial[2] + partial[3]);
}

}  // namespace

namespace {

// The error curve over every shift of the range; sum_overlap(o, shift,
// partial) adds the overlap's colour distances into the four partial sums.
// One loop for both implementations, so that they differ only in the sum.
template <class SumOverlap>
void ErrorCurve(const ColourBand& a, const ColourBand& b, const ColourCrossOptions& options,
                std::vector<double>& errors, std::vector<int>& overlaps, SumOverlap sum_overlap) {
  const int n_shifts = options.max_shift - options.min_shift + 1;
  errors.resize(n_shifts);
  overlaps.resize(n_shifts);
  for (int k = 0; k < n_shifts; ++k) {
    const int shift = options.min_shift + k;
    const Overlap o = OverlapAt(a.size(), b.size(), shift);
    overlaps[k] = o.size();
    if (o.size() < options.min_overlap) {
      errors[k] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    float partial[4] = {0, 0, 0, 0};
    sum_overlap(o, shift, partial);
    // Total error: the mean colour distance over the overlap (3.4).
    errors[k] = static_cast<double>(CombinePartialSums(partial)) / o.size();
  }
}

}  // namespace

void ColourCrossErrorsReference(const ColourBand& a, const ColourBand& b,
                                const ColourCrossOptions& options, std::vector<double>& errors,
                                std::vector<int>& overlaps) {
  ErrorCurve(a, b, options, errors, overlaps, [&](const Overlap& o, int shift, float* partial) {
    for (int i = o.begin; i < o.end; ++i) partial[(i - o.begin) % 4] += ColourDistance(a, i, b, i + shift);
  });
}

namespace {

// The colour distances of the overlap's samples from i on (i - o.begin a
// multiple of 4) added into the four partial sums: whole groups of four
// samples lane by lane (lane l takes the samples j = l mod 4 of the
// overlap: the reference's order exactly; IEEE add, mul and sqrt are exact
// per lane, and this file is compiled without FMA contraction, see
// CMakeLists.txt), then the rest one by one.
void ContinueOverlap(const ColourBand& a, const ColourBand& b, const Overlap& o, int shift, int i,
                     float* partial) {
#if CV_SIMD128
  cv::v_float32x4 sum = cv::v_load(partial);
  for (; i + 4 <= o.end; i += 4) {
    const int j = i + shift;
    const cv::v_float32x4 db = cv::v_load(&a.b[i]) - cv::v_load(&b.b[j]);
    const cv::v_float32x4 dg = cv::v_load(&a.g[i]) - cv::v_load(&b.g[j]);
    const cv::v_float32x4 dr = cv::v_load(&a.r[i]) - cv::v_load(&b.r[j]);
    sum = sum + cv::v_sqrt((db * db + dg * dg) + dr * dr);
  }
  cv::v_store(partial, sum);
#endif
  for (; i < o.end; ++i) partial[(i - o.begin) % 4] += ColourDistance(a, i, b, i + shift);
}

#ifdef RAVEN_HAVE_AVX2_TARGET
RAVEN_TARGET_AVX2 inline __m256 LoadTwo(const float* high, const float* low) {
  return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(low)), _mm_loadu_ps(high), 1);
}

// Two shifts at once, one in each 128-bit half, as far as both overlaps
// have whole groups of four; each then goes on alone. Every partial sum
// takes the same samples in the same order as ContinueOverlap's.
RAVEN_TARGET_AVX2 void SumOverlapPair(const ColourBand& a, const ColourBand& b, const Overlap& o0,
                                      int shift0, float* partial0, const Overlap& o1, float* partial1) {
  const int shift1 = shift0 + 1;
  const int steps = std::min(o0.size(), o1.size()) / 4;
  int i0 = o0.begin, i1 = o1.begin;
  __m256 sum = _mm256_setzero_ps();
  for (int t = 0; t < steps; ++t, i0 += 4, i1 += 4) {
    const int j0 = i0 + shift0, j1 = i1 + shift1;
    const __m256 db = _mm256_sub_ps(LoadTwo(&a.b[i1], &a.b[i0]), LoadTwo(&b.b[j1], &b.b[j0]));
    const __m256 dg = _mm256_sub_ps(LoadTwo(&a.g[i1], &a.g[i0]), LoadTwo(&b.g[j1], &b.g[j0]));
    const __m256 dr = _mm256_sub_ps(LoadTwo(&a.r[i1], &a.r[i0]), LoadTwo(&b.r[j1], &b.r[j0]));
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(db, db), _mm256_mul_ps(dg, dg)),
                                    _mm256_mul_ps(dr, dr));
    sum = _mm256_add_ps(sum, _mm256_sqrt_ps(d2));
  }
  _mm_storeu_ps(partial0, _mm256_castps256_ps128(sum));
  _mm_storeu_ps(partial1, _mm256_extractf128_ps(sum, 1));
  ContinueOverlap(a, b, o0, shift0, i0, partial0);
  ContinueOverlap(a, b, o1, shift1, i1, partial1);
}

// The error curve of a search in which every shift overlaps all of band a
// (shift >= 0 and shift + na <= nb, as feature group correspondence's
// perspective constraint gives, 3.6): eight neighbouring shifts per vector,
// sample i of a against b's samples i + shift .. i + shift + 7, with four
// accumulators by i mod 4 - the reference's partial sums, lane by lane, in
// its order, so the same curve bit for bit. No per-shift bookkeeping: the
// narrow windows of a 160x120 frame (6 px against 48 shifts) spent more on
// it than on the distances. `first`: the first shift; n >= 8 shifts; the
// last group ends at the last shift (it may repeat some of the one before).
RAVEN_TARGET_AVX2 void FullOverlapCurveAvx2(const ColourBand& a, const ColourBand& b, int first, int n,
                                            double* errors) {
  const int na = a.size();
  const double count = static_cast<double>(na);
  for (int k0 = 0; k0 < n; k0 += 8) {
    const int k = std::min(k0, n - 8);
    __m256 acc[4] = {_mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps(), _mm256_setzero_ps()};
    const float* pb = &b.b[first + k];
    const float* pg = &b.g[first + k];
    const float* pr = &b.r[first + k];
    for (int i = 0; i < na; ++i) {
      const __m256 db = _mm256_sub_ps(_mm256_set1_ps(a.b[i]), _mm256_loadu_ps(pb + i));
      const __m256 dg = _mm256_sub_ps(_mm256_set1_ps(a.g[i]), _mm256_loadu_ps(pg + i));
      const __m256 dr = _mm256_sub_ps(_mm256_set1_ps(a.r[i]), _mm256_loadu_ps(pr + i));
      const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(db, db), _mm256_mul_ps(dg, dg)),
                                      _mm256_mul_ps(dr, dr));
      acc[i & 3] = _mm256_add_ps(acc[i & 3], _mm256_sqrt_ps(d2));
    }
    alignas(32) float total[8];
    _mm256_store_ps(total, _mm256_add_ps(_mm256_add_ps(acc[0], acc[1]), _mm256_add_ps(acc[2], acc[3])));
    for (int l = 0; l < 8; ++l) errors[k + l] = static_cast<double>(total[l]) / count;
  }
}
#endif

}  // namespace

void ColourCrossErrors(const ColourBand& a, const ColourBand& b, const ColourCrossOptions& options,
                       std::vector<double>& errors, std::vector<int>& overlaps) {
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (CpuHasAvx2Fma()) {
    // Pairs of neighbouring shifts in one 8-lane vector, each the same
    // float operations in the same order as below: the same curve bit for
    // bit, half the square roots' issue slots.
    const int n_shifts = options.max_shift - options.min_shift + 1;
    errors.resize(n_shifts);
    overlaps.resize(n_shifts);
    if (n_shifts >= 8 && options.min_shift >= 0 && options.max_shift + a.size() <= b.size() &&
        a.size() >= std::max(1, options.min_overlap)) {
      FullOverlapCurveAvx2(a, b, options.min_shift, n_shifts, errors.data());
      std::fill(overlaps.begin(), overlaps.end(), a.size());
      return;
    }
    const auto finish = [&](int k, const Overlap& o, const float* partial) {
      errors[k] = static_cast<double>(CombinePartialSums(partial)) / o.size();
    };
    for (int k = 0; k < n_shifts;) {
      const int shift = options.min_shift + k;
      const Overlap o0 = OverlapAt(a.size(), b.size(), shift);
      overlaps[k] = o0.size();
      if (o0.size() < options.min_overlap) {
        errors[k++] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      float p0[4] = {0, 0, 0, 0};
      if (k + 1 < n_shifts) {
        const Overlap o1 = OverlapAt(a.size(), b.size(), shift + 1);
        if (o1.size() >= options.min_overlap) {
          float p1[4] = {0, 0, 0, 0};
          SumOverlapPair(a, b, o0, shift, p0, o1, p1);
          overlaps[k + 1] = o1.size();
          finish(k, o0, p0);
          finish(k + 1, o1, p1);
          k += 2;
          continue;
        }
      }
      ContinueOverlap(a, b, o0, shift, o0.begin, p0);
      finish(k, o0, p0);
      ++k;
    }
    return;
  }
#endif
  ErrorCurve(a, b, options, errors, overlaps, [&](const Overlap& o, int shift, float* partial) {
    ContinueOverlap(a, b, o, shift, o.begin, partial);
  });
}

double ColourCrossErrorAt(const ColourBand& a, const ColourBand& b, double shift, int min_overlap) {
  const int whole = static_cast<int>(std::floor(shift));
  const float t = static_cast<float>(shift - whole);
  const int na = a.size(), nb = b.size();
  // Sample i of a meets b between j = i + whole and j + 1: both must exist.
  const int begin = std::max(0, -whole);
  const int end = std::min(na, nb - whole - (t > 0 ? 1 : 0));
  const int overlap = end - begin;
  if (overlap < min_overlap || overlap <= 0) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (int i = begin; i < end; ++i) {
    const int j = i + whole;
    const int j1 = t > 0 ? j + 1 : j;
    const float bb = b.b[j] + t * (b.b[j1] - b.b[j]);
    const float bg = b.g[j] + t * (b.g[j1] - b.g[j]);
    const float br = b.r[j] + t * (b.r[j1] - b.r[j]);
    const float db = a.b[i] - bb, dg = a.g[i] - bg, dr = a.r[i] - br;
    sum += std::sqrt(db * db + dg * dg + dr * dr);
  }
  return sum / overlap;
}

namespace {

// The minimum over t in (0, 1) of the mean colour distance between band a
// and band b read at i + whole + t, b linearly interpolated - the quantity
// ColourCrossErrorAt gives for a shift of whole + t. Each sample's distance
// |u + t v| (u = a_i - b_j, v = b_j - b_j+1) is the norm of an affine
// function of t, so the mean is convex: its minimum is where the derivative
// changes sign, found by Newton steps kept inside a bisection bracket. This
// replaces a golden-section search of 26 evaluations by about five, with
// the minimum to 1e-7 px rather than 1e-5 px.
struct InterpolatedMinimum {
  bool valid = false;  // false when the overlap at fractional shifts is below min_overlap
  double t = 0;        // the minimising fraction, [0, 1]
  double error = 0;    // the mean colour distance there
};

// The first and second derivative of the summed distance at t, and the sum,
// from the per-sample terms of MinimiseInterpolatedError (n samples padded
// to a multiple of 4 with zero terms, which add nothing). Four lanes, sample
// i into lane i % 4, combined as (l0 + l1) + (l2 + l3): the loop vectorises
// (the terms do not change between the Newton steps; only t does).
struct InterpolatedDerivatives {
  double d1 = 0, d2 = 0, sum = 0;
};
// The seven rows of `padded` terms: u (b, g, r), v (b, g, r), |v|^2.
inline std::array<const double*, 7> TermRows(const double* terms, int padded) {
  std::array<const double*, 7> rows;
  for (int k = 0; k < 7; ++k) rows[k] = terms + static_cast<size_t>(k) * padded;
  return rows;
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// The same, the four lanes in one vector: each lane the 2-lane loop's
// operations in its order.
RAVEN_TARGET_AVX2 InterpolatedDerivatives EvaluateInterpolatedAvx2(const double* terms, int padded,
                                                                   double t) {
  const auto [ub, ug, ur, vb, vg, vr, vv] = TermRows(terms, padded);
  const __m256d vt = _mm256_set1_pd(t), tiny = _mm256_set1_pd(1e-12), one = _mm256_set1_pd(1.0);
  __m256d s1 = _mm256_setzero_pd(), s2 = s1, sn = s1;
  for (int k = 0; k < padded; k += 4) {
    const __m256d bv = _mm256_loadu_pd(vb + k), gv = _mm256_loadu_pd(vg + k), rv = _mm256_loadu_pd(vr + k);
    const __m256d wb = _mm256_add_pd(_mm256_loadu_pd(ub + k), _mm256_mul_pd(vt, bv));
    const __m256d wg = _mm256_add_pd(_mm256_loadu_pd(ug + k), _mm256_mul_pd(vt, gv));
    const __m256d wr = _mm256_add_pd(_mm256_loadu_pd(ur + k), _mm256_mul_pd(vt, rv));
    const __m256d n = _mm256_sqrt_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(wb, wb), _mm256_mul_pd(wg, wg)), _mm256_mul_pd(wr, wr)));
    sn = _mm256_add_pd(sn, n);
    // 0 where n < tiny (a kink, or padding), else 1 / n.
    const __m256d inv = _mm256_andnot_pd(_mm256_cmp_pd(n, tiny, _CMP_LT_OQ), _mm256_div_pd(one, n));
    const __m256d slope = _mm256_mul_pd(
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(wb, bv), _mm256_mul_pd(wg, gv)), _mm256_mul_pd(wr, rv)), inv);
    s1 = _mm256_add_pd(s1, slope);
    s2 = _mm256_add_pd(s2, _mm256_mul_pd(_mm256_sub_pd(_mm256_loadu_pd(vv + k), _mm256_mul_pd(slope, slope)), inv));
  }
  alignas(32) double d1[4], d2[4], sum[4];
  _mm256_store_pd(d1, s1);
  _mm256_store_pd(d2, s2);
  _mm256_store_pd(sum, sn);
  return {(d1[0] + d1[1]) + (d1[2] + d1[3]), (d2[0] + d2[1]) + (d2[2] + d2[3]),
          (sum[0] + sum[1]) + (sum[2] + sum[3])};
}
#endif

InterpolatedDerivatives EvaluateInterpolated(const double* terms, int padded, double t) {
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (CpuHasAvx2Fma()) return EvaluateInterpolatedAvx2(terms, padded, t);
#endif
  const auto [ub, ug, ur, vb, vg, vr, vv] = TermRows(terms, padded);
  double d1[4] = {0, 0, 0, 0}, d2[4] = {0, 0, 0, 0}, sum[4] = {0, 0, 0, 0};
  int i = 0;
#if CV_SIMD128_64F
  // Lanes 0-1 and 2-3 as two 2-lane vectors: the scalar loop's order
  // exactly (IEEE add, mul, div and sqrt are exact per lane; no FMA).
  const cv::v_float64x2 vt = cv::v_setall_f64(t), tiny = cv::v_setall_f64(1e-12),
                        zero = cv::v_setzero_f64();
  cv::v_float64x2 s1[2] = {zero, zero}, s2[2] = {zero, zero}, sn[2] = {zero, zero};
  for (; i < padded; i += 4) {
    for (int h = 0; h < 2; ++h) {
      const int k = i + 2 * h;
      const cv::v_float64x2 bv = cv::v_load(vb + k), gv = cv::v_load(vg + k), rv = cv::v_load(vr + k);
      const cv::v_float64x2 wb = cv::v_load(ub + k) + vt * bv, wg = cv::v_load(ug + k) + vt * gv,
                            wr = cv::v_load(ur + k) + vt * rv;
      const cv::v_float64x2 n = cv::v_sqrt((wb * wb + wg * wg) + wr * wr);
      sn[h] = sn[h] + n;
      const cv::v_float64x2 inv = cv::v_select(n < tiny, zero, cv::v_setall_f64(1.0) / n);
      const cv::v_float64x2 slope = ((wb * bv + wg * gv) + wr * rv) * inv;
      s1[h] = s1[h] + slope;
      s2[h] = s2[h] + (cv::v_load(vv + k) - slope * slope) * inv;
    }
  }
  cv::v_store(d1, s1[0]);
  cv::v_store(d1 + 2, s1[1]);
  cv::v_store(d2, s2[0]);
  cv::v_store(d2 + 2, s2[1]);
  cv::v_store(sum, sn[0]);
  cv::v_store(sum + 2, sn[1]);
#endif
  for (; i < padded; i += 4) {
    for (int l = 0; l < 4; ++l) {
      const int k = i + l;
      const double wb = ub[k] + t * vb[k], wg = ug[k] + t * vg[k], wr = ur[k] + t * vr[k];
      const double n = std::sqrt((wb * wb + wg * wg) + wr * wr);
      sum[l] += n;
      // A kink of this term (n == 0) has no slope of its own; a padding
      // term is one.
      const double inv = n < 1e-12 ? 0.0 : 1.0 / n;
      const double slope = ((wb * vb[k] + wg * vg[k]) + wr * vr[k]) * inv;
      d1[l] += slope;
      d2[l] += (vv[k] - slope * slope) * inv;
    }
  }
  return {(d1[0] + d1[1]) + (d1[2] + d1[3]), (d2[0] + d2[1]) + (d2[2] + d2[3]),
          (sum[0] + sum[1]) + (sum[2] + sum[3])};
}

InterpolatedMinimum MinimiseInterpolatedError(const ColourBand& a, const ColourBand& b, int whole,
                                              int min_overlap, std::vector<double>& scratch) {
  InterpolatedMinimum m;
  // The overlap for t > 0 (sample i meets b between j and j + 1).
  const int begin = std::max(0, -whole);
  const int end = std::min(a.size(), b.size() - whole - 1);
  const int overlap = end - begin;
  if (overlap < min_overlap || overlap <= 0) return m;
  m.valid = true;
  // Sample i's distance at t is |u + t v|, u = a_i - b_j, v = b_j - b_j+1:
  // u, v and |v|^2 once, seven rows of `padded` doubles.
  const int padded = (overlap + 3) / 4 * 4;
  scratch.assign(7 * static_cast<size_t>(padded), 0.0);  // capacity kept: no allocation once warm
  double* const terms = scratch.data();
  for (int k = 0; k < overlap; ++k) {
    const int i = begin + k, j = i + whole;
    const double vb = static_cast<double>(b.b[j]) - b.b[j + 1];
    const double vg = static_cast<double>(b.g[j]) - b.g[j + 1];
    const double vr = static_cast<double>(b.r[j]) - b.r[j + 1];
    terms[k] = static_cast<double>(a.b[i]) - b.b[j];
    terms[padded + k] = static_cast<double>(a.g[i]) - b.g[j];
    terms[2 * padded + k] = static_cast<double>(a.r[i]) - b.r[j];
    terms[3 * padded + k] = vb;
    terms[4 * padded + k] = vg;
    terms[5 * padded + k] = vr;
    terms[6 * padded + k] = vb * vb + vg * vg + vr * vr;
  }
  const auto derivatives = [&](double t, double& d1, double& d2, double& sum) {
    const InterpolatedDerivatives d = EvaluateInterpolated(terms, padded, t);
    d1 = d.d1;
    d2 = d.d2;
    sum = d.sum;
  };
  double d1, d2, sum;
  double lo = 0, hi = 1;
  derivatives(lo, d1, d2, sum);
  const double d1_at_lo = d1;
  if (d1 >= 0) {
    m.t = 0;
    m.error = sum / overlap;
    return m;
  }
  derivatives(hi, d1, d2, sum);
  if (d1 <= 0) {
    m.t = 1;
    m.error = sum / overlap;
    return m;
  }
  // d1 < 0 at lo, > 0 at hi: Newton steps from where the secant of the
  // slope crosses zero, a bisection instead whenever a step would leave the
  // bracket or would not halve it (near a term's kink Newton alone
  // oscillates). 6.1 evaluations a search on the `raven` drive (seed 1;
  // 7.3 from the middle with a last evaluation at the end).
  double t = d1_at_lo / (d1_at_lo - d1), step = hi - lo, last_step = step;
  double t_evaluated = t;
  for (int iteration = 0; iteration < 64; ++iteration) {
    derivatives(t, d1, d2, sum);
    t_evaluated = t;
    if (d1 < 0) lo = t; else hi = t;
    const double newton = d2 > 0 ? t - d1 / d2 : -1.0;
    if (newton > lo && newton < hi && std::abs(2 * d1) <= std::abs(last_step * d2)) {
      last_step = step;
      step = newton - t;
      t = newton;
    } else {
      last_step = step;
      step = 0.5 * (hi - lo);
      t = lo + step;
    }
    if (std::abs(step) < 1e-7) break;
  }
  // The sum at the last step's end to first order (the step is under
  // 1e-7: the second-order term is below 1e-13), not another evaluation.
  sum += d1 * (t - t_evaluated);
  m.t = t;
  m.error = sum / overlap;
  return m;
}

}  // namespace

ColourCrossResult ColourCrossOptimize(const ColourBand& a, const ColourBand& b,
                                      const ColourCrossOptions& options,
                                      ColourCrossWorkspace& workspace) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("ColourCrossOptions: " + e);
  ColourCrossErrors(a, b, options, workspace.errors, workspace.overlaps);
  const std::vector<double>& e = workspace.errors;
  const int n = static_cast<int>(e.size());

  ColourCrossResult result;
  int best = -1;
  for (int k = 0; k < n; ++k) {
    if (std::isnan(e[k])) continue;
    if (best < 0 || e[k] < e[best]) best = k;  // first of equal minima: smallest shift
  }
  if (best < 0) return result;
  result.valid = true;
  result.shift = options.min_shift + best;
  result.error = e[best];
  result.overlap = workspace.overlaps[best];
  result.shift_subpx = result.shift;

  const bool has_left = best > 0 && !std::isnan(e[best - 1]);
  const bool has_right = best + 1 < n && !std::isnan(e[best + 1]);
  if (has_left && has_right) {
    const double em = e[best - 1], e0 = e[best], ep = e[best + 1];
    result.sharpness = 0.5 * ((em - e0) + (ep - e0));
    double delta = 0;
    if (options.subpixel == SubpixelFit::kParabola) {
      const double curvature = em - 2 * e0 + ep;
      if (curvature > 0) delta = 0.5 * (em - ep) / curvature;
    } else if (options.subpixel == SubpixelFit::kEquiangular) {
      // Two lines of equal and opposite slope through the three points.
      const double rise = std::max(em, ep) - e0;
      if (rise > 0) delta = 0.5 * (em - ep) / rise;
    } else if (options.subpixel == SubpixelFit::kInterpolated) {
      // The minimum of the interpolated error lies between the best shift
      // and its lower neighbour; on that interval the error is convex (see
      // InterpolatedMinimum), so its minimum is found exactly.
      const int lo0 = em < ep ? -1 : 0;
      const InterpolatedMinimum m = MinimiseInterpolatedError(a, b, result.shift + lo0, options.min_overlap,
                                                                  workspace.subpixel_terms);
      delta = m.valid && !(m.error > e0) ? lo0 + m.t : 0.0;  // else the whole-sample minimum is best
    }
    result.shift_subpx = result.shift + std::clamp(delta, -0.5, 0.5);
  }

  // Uniqueness: the lowest local minimum outside the best valley.
  result.rival_error = std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    if (std::abs(k - best) < options.rival_exclusion || std::isnan(e[k])) continue;
    const bool left_ok = k == 0 || std::isnan(e[k - 1]) || e[k] <= e[k - 1];
    const bool right_ok = k + 1 == n || std::isnan(e[k + 1]) || e[k] <= e[k + 1];
    if (left_ok && right_ok && e[k] < result.rival_error) {
      result.rival_error = e[k];
      result.rival_shift = options.min_shift + k;
    }
  }
  if (std::isfinite(result.rival_error)) {
    result.uniqueness_ratio = result.rival_error > 0 ? result.error / result.rival_error : 1.0;
  }
  return result;
}

}  // namespace raven
