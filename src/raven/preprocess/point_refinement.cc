#include "raven/preprocess/point_refinement.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/core/bgr_planes_avx2.h"
#include "raven/core/cpu_features.h"

#ifdef RAVEN_HAVE_AVX2_TARGET
#include <immintrin.h>
#endif

namespace raven {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Columns of padding after the left green plane, at least: the SAD search
// reads at most 31 bytes past a row's last needed pixel (hi <= W - 1 - r - x),
// and a Lucas-Kanade row reads `lanes` + 1 bytes from its first column (the
// portable kernel 17: one 16-byte load at the column after it).
constexpr int kSadPad = 32;

// One Lucas-Kanade iteration's sums over a left patch read on an unrotated
// grid at a fractional offset (ax, ay) from `top_left`: every pixel shares
// the four bilinear weights, so a template row is one vector of 8 floats
// (7 pixels and a zero lane) per row. The sample and its square are summed
// over the patch's columns only (`mask`); the gradients are zero past them.
struct PatchSums {
  float s = 0, ss = 0, gxs = 0, gys = 0;
};

using LkSumsFn = PatchSums (*)(const uint8_t*, size_t, float, float, const float*, const float*,
                               const float*, int, int);

// Any width (patch_radius other than 3), and the definition the vector
// kernels are tested against.
PatchSums LkPatchSumsScalar(const uint8_t* top_left, size_t step, float ax, float ay, const float* gx,
                            const float* gy, const float* mask, int rows, int lanes) {
  const float w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
  PatchSums out;
  for (int i = 0; i < rows; ++i) {
    const uint8_t* p = top_left + static_cast<size_t>(i) * step;
    const uint8_t* q = p + step;
    for (int j = 0; j < lanes; ++j) {
      const float v = w00 * p[j] + w01 * p[j + 1] + w10 * q[j] + w11 * q[j + 1];
      const size_t k = static_cast<size_t>(i) * lanes + j;
      out.s += mask[j] * v;
      out.ss += mask[j] * v * v;
      out.gxs += gx[k] * v;
      out.gys += gy[k] * v;
    }
  }
  return out;
}

#if CV_SIMD128
// Pixels p[0..7] as two float vectors. One 16-byte load (the rows are
// padded past the patch): cv::v_load_expand_q would read an unaligned int.
inline void LoadFloat8Halves(const uint8_t* p, cv::v_float32x4& lo, cv::v_float32x4& hi) {
  cv::v_uint16x8 w, unused;
  cv::v_expand(cv::v_load(p), w, unused);
  cv::v_uint32x4 a, b;
  cv::v_expand(w, a, b);
  lo = cv::v_cvt_f32(cv::v_reinterpret_as_s32(a));
  hi = cv::v_cvt_f32(cv::v_reinterpret_as_s32(b));
}

// 8 lanes as two 4-lane halves.
PatchSums LkPatchSums8(const uint8_t* top_left, size_t step, float ax, float ay, const float* gx,
                       const float* gy, const float* mask, int rows, int) {
  const cv::v_float32x4 w00 = cv::v_setall_f32((1 - ax) * (1 - ay)), w01 = cv::v_setall_f32(ax * (1 - ay));
  const cv::v_float32x4 w10 = cv::v_setall_f32((1 - ax) * ay), w11 = cv::v_setall_f32(ax * ay);
  const cv::v_float32x4 m_lo = cv::v_load(mask), m_hi = cv::v_load(mask + 4);
  cv::v_float32x4 s = cv::v_setzero_f32(), ss = s, sx = s, sy = s;
  for (int i = 0; i < rows; ++i) {
    const uint8_t* p = top_left + static_cast<size_t>(i) * step;
    const uint8_t* q = p + step;
    cv::v_float32x4 p0[2], p1[2], q0[2], q1[2];
    LoadFloat8Halves(p, p0[0], p0[1]);
    LoadFloat8Halves(p + 1, p1[0], p1[1]);
    LoadFloat8Halves(q, q0[0], q0[1]);
    LoadFloat8Halves(q + 1, q1[0], q1[1]);
    for (int h = 0; h < 2; ++h) {
      const int o = 4 * h;
      const cv::v_float32x4 v = w00 * p0[h] + w01 * p1[h] + w10 * q0[h] + w11 * q1[h];
      const cv::v_float32x4 mv = (h == 0 ? m_lo : m_hi) * v;
      s += mv;
      ss += mv * v;
      sx += cv::v_load(gx + 8 * i + o) * v;
      sy += cv::v_load(gy + 8 * i + o) * v;
    }
  }
  return {cv::v_reduce_sum(s), cv::v_reduce_sum(ss), cv::v_reduce_sum(sx), cv::v_reduce_sum(sy)};
}
#else
PatchSums LkPatchSums8(const uint8_t* top_left, size_t step, float ax, float ay, const float* gx,
                       const float* gy, const float* mask, int rows, int lanes) {
  return LkPatchSumsScalar(top_left, step, ax, ay, gx, gy, mask, rows, lanes);
}
#endif

#ifdef RAVEN_HAVE_AVX2_TARGET
RAVEN_TARGET_AVX2 inline __m256 LoadFloat8(const uint8_t* p) {
  return _mm256_cvtepi32_ps(
      _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}

RAVEN_TARGET_AVX2 PatchSums LkPatchSums8Avx2(const uint8_t* top_left, size_t step, float ax, float ay,
                                             const float* gx, const float* gy, const float* mask,
                                             int rows, int) {
  const __m256 w00 = _mm256_set1_ps((1 - ax) * (1 - ay)), w01 = _mm256_set1_ps(ax * (1 - ay));
  const __m256 w10 = _mm256_set1_ps((1 - ax) * ay), w11 = _mm256_set1_ps(ax * ay);
  const __m256 m = _mm256_loadu_ps(mask);
  __m256 s = _mm256_setzero_ps(), ss = s, sx = s, sy = s;
  for (int i = 0; i < rows; ++i) {
    const uint8_t* p = top_left + static_cast<size_t>(i) * step;
    const uint8_t* q = p + step;
    __m256 v = _mm256_mul_ps(w00, LoadFloat8(p));
    v = _mm256_fmadd_ps(w01, LoadFloat8(p + 1), v);
    v = _mm256_fmadd_ps(w10, LoadFloat8(q), v);
    v = _mm256_fmadd_ps(w11, LoadFloat8(q + 1), v);
    const __m256 mv = _mm256_mul_ps(m, v);
    s = _mm256_add_ps(s, mv);
    ss = _mm256_fmadd_ps(mv, v, ss);
    sx = _mm256_fmadd_ps(_mm256_loadu_ps(gx + 8 * i), v, sx);
    sy = _mm256_fmadd_ps(_mm256_loadu_ps(gy + 8 * i), v, sy);
  }
  return {Avx2HorizontalSum(s), Avx2HorizontalSum(ss), Avx2HorizontalSum(sx), Avx2HorizontalSum(sy)};
}
#endif

struct Fit {
  double intercept = 0, slope = 0;
  bool ok = false;
};

// Weighted least-squares line v = intercept + slope * (u - centre).
Fit WeightedLine(const std::vector<RegistrationPoint>& pts, const std::vector<double>& v,
                 const std::vector<double>& w, double centre) {
  double sw = 0, su = 0, sv = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    if (w[k] <= 0) continue;
    sw += w[k];
    su += w[k] * (pts[k].left.x - centre);
    sv += w[k] * v[k];
  }
  Fit f;
  if (sw <= 0) return f;
  const double mu = su / sw, mv = sv / sw;
  double suu = 0, suv = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    if (w[k] <= 0) continue;
    const double du = pts[k].left.x - centre - mu;
    suu += w[k] * du * du;
    suv += w[k] * du * (v[k] - mv);
  }
  if (!(suu > 0)) return f;
  f.slope = suv / suu;
  f.intercept = mv - f.slope * mu;
  f.ok = true;
  return f;
}


LkSumsFn ChooseLkSums(int lanes, bool avx2) {
  if (lanes != 8) return LkPatchSumsScalar;
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (avx2) return LkPatchSums8Avx2;
#else
  (void)avx2;
#endif
  return LkPatchSums8;
}

}  // namespace

std::string PointRefinementOptions::Check() const {
  if (grid_cols < 2 || grid_rows < 1) return "grid_cols/grid_rows: need at least 2 x 1 cells";
  if (patch_radius < 1 || patch_radius > 15) return "patch_radius: must be in [1, 15]";
  if (min_gradient < 0) return "min_gradient: must be >= 0";
  if (max_disparity_px >= 0 && max_disparity_px < min_disparity_px)
    return "max_disparity_px: must be >= min_disparity_px (or < 0 for a fraction of the width)";
  if (!(max_disparity_fraction > 0 && max_disparity_fraction < 1))
    return "max_disparity_fraction: must be in (0, 1)";
  if (!(uniqueness > 0 && uniqueness <= 1)) return "uniqueness: must be in (0, 1]";
  if (lk_iterations < 1) return "lk_iterations: must be >= 1";
  if (vertical_search_px < 0 || vertical_search_px > 8) return "vertical_search_px: must be in [0, 8]";
  if (!(lk_tolerance_px > 0)) return "lk_tolerance_px: must be > 0";
  if (!(max_vertical_step_px > 0)) return "max_vertical_step_px: must be > 0";
  if (!(huber_px > 0) || !(outlier_px > 0)) return "huber_px/outlier_px: must be > 0";
  if (min_points < 3) return "min_points: must be >= 3";
  return {};
}

namespace {

// The green channel of a CV_8UC3 image into `green` (CV_8UC1, same size,
// allocated), 16 pixels at a time: cv::extractChannel's general channel
// mixing costs as much as the whole candidate search.
void ExtractGreen(const cv::Mat& bgr, cv::Mat& green) {
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y);
    uint8_t* g = green.ptr<uint8_t>(y);
    int x = 0;
#if CV_SIMD128
    for (; x + 16 <= bgr.cols; x += 16) {
      cv::v_uint8x16 b, gg, r;
      cv::v_load_deinterleave(p + 3 * x, b, gg, r);
      cv::v_store(g + x, gg);
    }
#endif
    for (; x < bgr.cols; ++x) g[x] = p[3 * x + 1];
  }
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// The same by byte shuffles (the baseline build's deinterleave has none).
RAVEN_TARGET_AVX2 void ExtractGreenAvx2(const cv::Mat& bgr, cv::Mat& green) {
  for (int y = 0; y < bgr.rows; ++y) {
    const uint8_t* p = bgr.ptr<uint8_t>(y);
    uint8_t* g = green.ptr<uint8_t>(y);
    int x = 0;
    for (; x + 16 <= bgr.cols; x += 16)
      _mm_storeu_si128(reinterpret_cast<__m128i*>(g + x), BgrPlane8(LoadBgrBlock16(p + 3 * x), 1));
    for (; x < bgr.cols; ++x) g[x] = p[3 * x + 1];
  }
}
#endif

// One row of the candidate search (PrepareRegistrationPoints): each column's
// score, the weaker of its two central differences, and the column's best
// score so far with the first row reaching it. Columns 1 .. W-2.
void UpdateColumnMaxima(const uint8_t* row, const uint8_t* up, const uint8_t* down, int W, int y,
                        uint8_t* best, uint16_t* best_row) {
  for (int x = 1; x < W - 1; ++x) {
    const auto score =
        static_cast<uint8_t>(std::min(std::abs(row[x + 1] - row[x - 1]), std::abs(down[x] - up[x])));
    // Branch-free, so that the compiler vectorises it.
    const bool better = score > best[x];
    best[x] = better ? score : best[x];
    best_row[x] = better ? static_cast<uint16_t>(y) : best_row[x];
  }
}

#ifdef RAVEN_HAVE_AVX2_TARGET
RAVEN_TARGET_AVX2 inline __m256i Load32(const uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

// The same, 32 columns a step.
RAVEN_TARGET_AVX2 void UpdateColumnMaximaAvx2(const uint8_t* row, const uint8_t* up, const uint8_t* down,
                                              int W, int y, uint8_t* best, uint16_t* best_row) {
  const __m256i row_index = _mm256_set1_epi16(static_cast<short>(y));
  int x = 1;
  for (; x + 32 <= W - 1; x += 32) {
    const __m256i l = Load32(row + x - 1), r = Load32(row + x + 1), u = Load32(up + x), d = Load32(down + x);
    const __m256i gx = _mm256_or_si256(_mm256_subs_epu8(l, r), _mm256_subs_epu8(r, l));
    const __m256i gy = _mm256_or_si256(_mm256_subs_epu8(u, d), _mm256_subs_epu8(d, u));
    const __m256i score = _mm256_min_epu8(gx, gy), b = Load32(best + x);
    // All-ones bytes where the score beats the column's best (not <=),
    // widened to all-ones words by sign extension.
    const __m256i not_better = _mm256_cmpeq_epi8(_mm256_max_epu8(score, b), b);
    const __m256i better = _mm256_xor_si256(not_better, _mm256_set1_epi8(-1));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(best + x), _mm256_max_epu8(score, b));
    const __m256i lo = _mm256_cvtepi8_epi16(_mm256_castsi256_si128(better));
    const __m256i hi = _mm256_cvtepi8_epi16(_mm256_extracti128_si256(better, 1));
    __m256i* br = reinterpret_cast<__m256i*>(best_row + x);
    _mm256_storeu_si256(br, _mm256_blendv_epi8(_mm256_loadu_si256(br), row_index, lo));
    _mm256_storeu_si256(br + 1, _mm256_blendv_epi8(_mm256_loadu_si256(br + 1), row_index, hi));
  }
  // The rest as the portable loop does them.
  if (x < W - 1) UpdateColumnMaxima(row + x - 1, up + x - 1, down + x - 1, W - x + 1, y, best + x - 1, best_row + x - 1);
}
#endif

// The template of a candidate, built when a round first needs it (a
// candidate whose SAD match fails never does): the right image turned by
// -roll about the point, T'(o) = T(R^-1 o), so that the left patch can be
// read on an unrotated grid. To first order in the grid's displacement
// d(o) = (R^-1 - I) o (under 0.2 px at the patch's corners for 3 degrees)
// that is T + grad T . d, and its gradient is R grad T; the gradients are
// central differences (inverse compositional Lucas-Kanade keeps them and
// the Hessian fixed). Measured on the 124 sweep pairs against resampling
// the turned grid bilinearly: the same roll error (0.043 deg rms). False
// when the patch cannot be located (flat, or an edge without a corner).
bool BuildTemplate(const cv::Mat& right, double cos_roll, double sin_roll, int r, int lanes,
                   PointCandidate& cand, float* gxs, float* gys) {
  const int side = 2 * r + 1;
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(right.step[0]);
  const float c = static_cast<float>(cos_roll), s = static_cast<float>(sin_roll);
  float patch[31 * 31];
  double sum = 0;
  for (int i = 0; i < side; ++i) {
    std::fill(gxs + i * lanes + side, gxs + (i + 1) * lanes, 0.0f);
    std::fill(gys + i * lanes + side, gys + (i + 1) * lanes, 0.0f);
    const uint8_t* row = right.ptr<uint8_t>(cand.y + i - r) + cand.x - r;
    const float oi = static_cast<float>(i - r);
    for (int j = 0; j < side; ++j) {
      const float oj = static_cast<float>(j - r);
      const float gx = 0.5f * (static_cast<float>(row[j + 1]) - static_cast<float>(row[j - 1]));
      const float gy = 0.5f * (static_cast<float>(row[j + step]) - static_cast<float>(row[j - step]));
      const float v = static_cast<float>(row[j]) + gx * ((c - 1) * oj + s * oi) +
                      gy * (-s * oj + (c - 1) * oi);
      patch[i * side + j] = v;
      gxs[i * lanes + j] = c * gx - s * gy;
      gys[i * lanes + j] = s * gx + c * gy;
      sum += v;
    }
  }
  cand.mean = sum / (static_cast<double>(side) * side);
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const double dev = patch[i * side + j] - cand.mean;
      const double gx = gxs[i * lanes + j], gy = gys[i * lanes + j];
      cand.variance += dev * dev;
      cand.hxx += gx * gx;
      cand.hxy += gx * gy;
      cand.hyy += gy * gy;
      cand.sum_gx += gx;
      cand.sum_gy += gy;
      cand.gx_dev += gx * dev;
      cand.gy_dev += gy * dev;
    }
  cand.det = cand.hxx * cand.hyy - cand.hxy * cand.hxy;
  return cand.det > 1e-6 * (cand.hxx + cand.hyy) * (cand.hxx + cand.hyy) &&
         cand.variance > 1e-3 * side * side;
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// BuildTemplate for 7x7 patches, a row of 8 lanes at a time (the eighth
// masked), the sums in float vectors.
RAVEN_TARGET_AVX2 bool BuildTemplate7Avx2(const cv::Mat& right, double cos_roll, double sin_roll,
                                          const float* mask, PointCandidate& cand, float* gxs,
                                          float* gys) {
  constexpr int r = 3, side = 7;
  const std::ptrdiff_t step = static_cast<std::ptrdiff_t>(right.step[0]);
  const __m256 c = _mm256_set1_ps(static_cast<float>(cos_roll));
  const __m256 s = _mm256_set1_ps(static_cast<float>(sin_roll));
  const __m256 c1 = _mm256_set1_ps(static_cast<float>(cos_roll - 1));
  const __m256 half = _mm256_set1_ps(0.5f);
  const __m256 m = _mm256_loadu_ps(mask);
  const __m256 oj = _mm256_setr_ps(-3, -2, -1, 0, 1, 2, 3, 4);
  __m256 sv = _mm256_setzero_ps(), svv = sv, sxx = sv, sxy = sv, syy = sv, sx = sv, sy = sv, sxv = sv,
         syv = sv;
  for (int i = 0; i < side; ++i) {
    const uint8_t* row = right.ptr<uint8_t>(cand.y + i - r) + cand.x - r;
    const __m256 oi = _mm256_set1_ps(static_cast<float>(i - r));
    const __m256 centre = LoadFloat8(row);
    const __m256 gx0 = _mm256_mul_ps(half, _mm256_sub_ps(LoadFloat8(row + 1), LoadFloat8(row - 1)));
    const __m256 gy0 = _mm256_mul_ps(half, _mm256_sub_ps(LoadFloat8(row + step), LoadFloat8(row - step)));
    // T + grad T . d, d = ((c - 1) oj + s oi, -s oj + (c - 1) oi).
    const __m256 dx = _mm256_fmadd_ps(c1, oj, _mm256_mul_ps(s, oi));
    const __m256 dy = _mm256_fmsub_ps(c1, oi, _mm256_mul_ps(s, oj));
    const __m256 v = _mm256_mul_ps(m, _mm256_fmadd_ps(gx0, dx, _mm256_fmadd_ps(gy0, dy, centre)));
    // R grad T, zero on the masked lane.
    const __m256 gx = _mm256_mul_ps(m, _mm256_fmsub_ps(c, gx0, _mm256_mul_ps(s, gy0)));
    const __m256 gy = _mm256_mul_ps(m, _mm256_fmadd_ps(s, gx0, _mm256_mul_ps(c, gy0)));
    _mm256_storeu_ps(gxs + 8 * i, gx);
    _mm256_storeu_ps(gys + 8 * i, gy);
    sv = _mm256_add_ps(sv, v);
    svv = _mm256_fmadd_ps(v, v, svv);
    sxx = _mm256_fmadd_ps(gx, gx, sxx);
    sxy = _mm256_fmadd_ps(gx, gy, sxy);
    syy = _mm256_fmadd_ps(gy, gy, syy);
    sx = _mm256_add_ps(sx, gx);
    sy = _mm256_add_ps(sy, gy);
    sxv = _mm256_fmadd_ps(gx, v, sxv);
    syv = _mm256_fmadd_ps(gy, v, syv);
  }
  const double n = side * side;
  const double sum = Avx2HorizontalSum(sv);
  cand.mean = sum / n;
  cand.variance = Avx2HorizontalSum(svv) - sum * cand.mean;
  cand.hxx = Avx2HorizontalSum(sxx);
  cand.hxy = Avx2HorizontalSum(sxy);
  cand.hyy = Avx2HorizontalSum(syy);
  cand.sum_gx = Avx2HorizontalSum(sx);
  cand.sum_gy = Avx2HorizontalSum(sy);
  cand.gx_dev = Avx2HorizontalSum(sxv) - cand.mean * cand.sum_gx;
  cand.gy_dev = Avx2HorizontalSum(syv) - cand.mean * cand.sum_gy;
  cand.det = cand.hxx * cand.hyy - cand.hxy * cand.hxy;
  return cand.det > 1e-6 * (cand.hxx + cand.hyy) * (cand.hxx + cand.hyy) && cand.variance > 1e-3 * n;
}
#endif

}  // namespace

void PrepareRegistrationPoints(const cv::Mat& left, const cv::Mat& right, double roll_deg,
                               const PointRefinementOptions& o, PointRefinementWorkspace& ws) {
  if (left.type() != CV_8UC3 || right.type() != CV_8UC3 || left.size() != right.size())
    throw std::invalid_argument("PrepareRegistrationPoints: need two CV_8UC3 images of one size");
  if (left.rows > 65535 || left.cols > 65535)  // the candidate search keeps rows and columns in 16 bits
    throw std::invalid_argument("PrepareRegistrationPoints: images larger than 65535 pixels a side");
  if (const std::string e = o.Check(); !e.empty())
    throw std::invalid_argument("PointRefinementOptions." + e);
  const int W = right.cols, H = right.rows, r = o.patch_radius, side = 2 * r + 1;
  ws.lanes = (side + 7) / 8 * 8;
  const int lanes = ws.lanes;
  // Green carries most of the luminance of a Bayer camera and needs no
  // conversion: one channel out of three.
  // The left plane is padded on the right so that the SAD search's and the
  // Lucas-Kanade rows' vector loads never leave the buffer (and need no
  // tail).
  const int pad = std::max(kSadPad, lanes + 1);
  ws.left_padded.create(left.rows, left.cols + pad, CV_8UC1);
  ws.left_padded.colRange(left.cols, left.cols + pad).setTo(0);
  ws.left_green = ws.left_padded.colRange(0, left.cols);
  ws.right_green.create(right.size(), CV_8UC1);
  ws.avx2 = o.use_avx2 && CpuHasAvx2Fma();
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (ws.avx2) {
    ExtractGreenAvx2(left, ws.left_green);
    ExtractGreenAvx2(right, ws.right_green);
  } else
#endif
  {
    ExtractGreen(left, ws.left_green);
    ExtractGreen(right, ws.right_green);
  }
  ws.candidates.clear();
  ws.rounds = 0;
  ws.last_valid = false;
  const cv::Mat& R = ws.right_green;
  const size_t cells = static_cast<size_t>(o.grid_rows) * o.grid_cols;
  const size_t area = static_cast<size_t>(side) * lanes;
  // Each template writes all its lanes (zero past the patch): no clearing.
  ws.grad_x.resize(cells * area);
  ws.grad_y.resize(cells * area);
  ws.lane_mask.assign(lanes, 0.0f);
  std::fill(ws.lane_mask.begin(), ws.lane_mask.begin() + side, 1.0f);
  // The template's central differences reach r + 1 pixels from the point.
  ws.template_cos = std::cos(roll_deg * kDegToRad);
  ws.template_sin = std::sin(roll_deg * kDegToRad);
  const int margin = r + 1;
  if (W < 2 * margin + 4 || H < 2 * margin + 4) return;

  // Candidate search: the pixel of each cell whose weaker central-difference
  // gradient is largest, the first in raster order on ties. Per band of
  // cell rows, the gradient score of each row is computed 16 pixels at a
  // time and kept per column as its maximum and the first row reaching it;
  // then each cell takes the best of its columns.
  // (The vector loop stops 32 columns short of column W-1: no padding.)
  ws.best_score.assign(W, 0);
  ws.best_row.assign(W, 0);
  for (int gr = 0; gr < o.grid_rows; ++gr) {
    const int y0 = std::max(margin, gr * H / o.grid_rows);
    const int y1 = std::min(H - margin - 1, (gr + 1) * H / o.grid_rows);
    // A column that never beats 0 keeps the band's first row: the first
    // row reaching its maximum.
    std::fill(ws.best_score.begin(), ws.best_score.end(), uint8_t{0});
    std::fill(ws.best_row.begin(), ws.best_row.end(), static_cast<uint16_t>(y0));
    for (int y = y0; y < y1; ++y) {
#ifdef RAVEN_HAVE_AVX2_TARGET
      if (ws.avx2) {
        UpdateColumnMaximaAvx2(R.ptr<uint8_t>(y), R.ptr<uint8_t>(y - 1), R.ptr<uint8_t>(y + 1), W, y,
                               ws.best_score.data(), ws.best_row.data());
        continue;
      }
#endif
      UpdateColumnMaxima(R.ptr<uint8_t>(y), R.ptr<uint8_t>(y - 1), R.ptr<uint8_t>(y + 1), W, y,
                         ws.best_score.data(), ws.best_row.data());
    }
    for (int gc = 0; gc < o.grid_cols; ++gc) {
      const int x0 = std::max(margin, gc * W / o.grid_cols);
      const int x1 = std::min(W - margin - 1, (gc + 1) * W / o.grid_cols);
      // The highest score, on ties the first row, then the first column:
      // the largest key score | ~row | ~column (branch-free).
      uint64_t key = 0;
      for (int x = x0; x < x1; ++x)
        key = std::max(key, static_cast<uint64_t>(ws.best_score[x]) << 32 |
                                static_cast<uint64_t>(0xffffu - ws.best_row[x]) << 16 |
                                static_cast<uint64_t>(0xffffu - x));
      if (x1 <= x0) continue;
      const int best = static_cast<int>(key >> 32);
      const int bx = static_cast<int>(0xffffu - (key & 0xffffu));
      const int by = static_cast<int>(0xffffu - ((key >> 16) & 0xffffu));
      if (best < o.min_gradient) continue;

      PointCandidate cand;
      cand.x = bx;
      cand.y = by;
      cand.offset = ws.candidates.size() * area;
      ws.candidates.push_back(cand);
    }
  }
}

namespace {

// The template's pixels for the SAD search, each repeated over a vector's
// 16 lanes (loaded once per pixel, not broadcast per disparity block).
void SplatTemplate(const uint8_t* a, size_t a_step, int side, uint8_t* splat) {
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j, splat += 16) {
      const uint8_t v = a[static_cast<size_t>(i) * a_step + j];
#if CV_SIMD128
      cv::v_store(splat, cv::v_setall_u8(v));
#else
      std::fill(splat, splat + 16, v);
#endif
    }
}

// SAD of the (2r+1)^2 template against the left rows for every disparity
// of [lo, lo + n): sad[d - lo] = sum |a[i][j] - b[i][j + d - lo]|,
// vectorised across disparities (16 at a time), each block's sums kept in
// registers over the whole patch. `splat`: SplatTemplate's.
void SadOverDisparities(const uint8_t*, size_t, const uint8_t* splat, const uint8_t* b, size_t b_step,
                        int side, int n, uint16_t* sad) {
#if CV_SIMD128
  // Whole vectors only: the buffers are padded (kSadPad) past n.
  for (int d = 0; d < n; d += 16) {
    cv::v_uint16x8 lo16 = cv::v_setzero_u16(), hi16 = cv::v_setzero_u16();
    const uint8_t* t = splat;
    for (int i = 0; i < side; ++i) {
      const uint8_t* br = b + static_cast<size_t>(i) * b_step + d;
      for (int j = 0; j < side; ++j, t += 16) {
        const cv::v_uint8x16 diff = cv::v_absdiff(cv::v_load(t), cv::v_load(br + j));
        cv::v_uint16x8 l, h;
        cv::v_expand(diff, l, h);
        lo16 += l;  // saturating: a patch of 31^2 cannot wrap
        hi16 += h;
      }
    }
    cv::v_store(sad + d, lo16);
    cv::v_store(sad + d + 8, hi16);
  }
#else
  std::fill(sad, sad + n, uint16_t{0});
  const uint8_t* t = splat;
  for (int i = 0; i < side; ++i) {
    const uint8_t* br = b + static_cast<size_t>(i) * b_step;
    for (int j = 0; j < side; ++j, t += 16)
      for (int d = 0; d < n; ++d)
        sad[d] = static_cast<uint16_t>(std::min(65535, sad[d] + std::abs(t[0] - br[j + d])));
  }
#endif
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// 32 disparities at a time. The 16-bit sums come out of the byte unpacks
// lane-interleaved (lo: d 0-7 and 16-23, hi: 8-15 and 24-31) and are put
// back in order at the store.
RAVEN_TARGET_AVX2 void SadOverDisparitiesAvx2(const uint8_t*, size_t, const uint8_t* splat,
                                              const uint8_t* b, size_t b_step, int side, int n,
                                              uint16_t* sad) {
  const __m256i zero = _mm256_setzero_si256();
  for (int d = 0; d < n; d += 32) {
    __m256i lo = zero, hi = zero;
    const uint8_t* t = splat;
    for (int i = 0; i < side; ++i) {
      const uint8_t* br = b + static_cast<size_t>(i) * b_step + d;
      for (int j = 0; j < side; ++j, t += 16) {
        const __m256i tv = _mm256_broadcastsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(t)));
        const __m256i x = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(br + j));
        const __m256i diff = _mm256_sub_epi8(_mm256_max_epu8(tv, x), _mm256_min_epu8(tv, x));
        lo = _mm256_adds_epu16(lo, _mm256_unpacklo_epi8(diff, zero));
        hi = _mm256_adds_epu16(hi, _mm256_unpackhi_epi8(diff, zero));
      }
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(sad + d), _mm256_permute2x128_si256(lo, hi, 0x20));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(sad + d + 16), _mm256_permute2x128_si256(lo, hi, 0x31));
  }
}
#endif

#ifdef RAVEN_HAVE_AVX2_TARGET
// 7x7 templates, 16 disparities at a time by the multiple-SAD instruction:
// per template row, one vpmpsadbw per 4-pixel block gives a block's SAD at 8
// consecutive disparities in each 128-bit lane (the high lane 8 further
// on). The second block is columns 4-7 with the template's column 7 set to
// zero, which adds the left pixel under it, |0 - L| = L: that sum is kept
// apart and subtracted, so the result is the 7x7 SAD exactly, the portable
// kernels' bit for bit, at about a third of the instructions.
RAVEN_TARGET_AVX2 void SadOverDisparities7Mpsadbw(const uint8_t* a, size_t a_step, const uint8_t*,
                                                  const uint8_t* b, size_t b_step, int, int n,
                                                  uint16_t* sad) {
  constexpr int side = 7;
  // Each template row's 8 bytes in one load (column 7 exists: candidates
  // lie r + 1 pixels inside the image), column 7 then cleared.
  __m256i rows[side];
  const __m256i keep7 = _mm256_set1_epi64x(0x00ffffffffffffffLL);
  for (int i = 0; i < side; ++i)
    rows[i] = _mm256_and_si256(
        _mm256_broadcastq_epi64(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(a + static_cast<size_t>(i) * a_step))),
        keep7);
  for (int d = 0; d < n; d += 16) {
    __m256i sum = _mm256_setzero_si256(), extra = sum;
    for (int i = 0; i < side; ++i) {
      const uint8_t* br = b + static_cast<size_t>(i) * b_step + d;
      // Low lane: bytes d..d+15; high lane: d+8..d+23.
      const __m256i x = _mm256_permute4x64_epi64(
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(br)), 0x94);
      sum = _mm256_add_epi16(sum, _mm256_mpsadbw_epu8(x, rows[i], 0x00));
      // a offset 4, template block 1 (bytes 4-7), in both lanes.
      sum = _mm256_add_epi16(sum, _mm256_mpsadbw_epu8(x, rows[i], 0x2d));
      extra = _mm256_add_epi16(
          extra, _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(br + 7))));
    }
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(sad + d), _mm256_sub_epi16(sum, extra));
  }
}
#endif

// The smallest of v[k] over k in [0, n) outside [skip_lo, skip_hi); 65535
// when there is none. Whole vectors are read (v is padded past n), the
// lanes outside masked in registers: storing into the tail first would make
// every vector load wait for the stores.
uint16_t MinimumValue(const uint16_t* v, int n, int skip_lo = 0, int skip_hi = 0) {
#if CV_SIMD128
  const cv::v_uint16x8 lanes(0, 1, 2, 3, 4, 5, 6, 7), all = cv::v_setall_u16(65535);
  const cv::v_uint16x8 end = cv::v_setall_u16(static_cast<uint16_t>(n));
  const cv::v_uint16x8 lo = cv::v_setall_u16(static_cast<uint16_t>(skip_lo));
  const cv::v_uint16x8 hi = cv::v_setall_u16(static_cast<uint16_t>(skip_hi));
  cv::v_uint16x8 m = all;
  for (int k = 0; k < n; k += 8) {
    const cv::v_uint16x8 idx = lanes + cv::v_setall_u16(static_cast<uint16_t>(k));
    const cv::v_uint16x8 keep = (idx < end) & ((idx < lo) | (idx >= hi));
    m = cv::v_min(m, cv::v_select(keep, cv::v_load(v + k), all));
  }
  return cv::v_reduce_min(m);
#else
  uint16_t m = 65535;
  for (int k = 0; k < n; ++k)
    if (k < skip_lo || k >= skip_hi) m = std::min(m, v[k]);
  return m;
#endif
}

// Index of the first minimum of v[0, n), n >= 1.
int MinimumIndex(const uint16_t* v, int n) {
  const uint16_t lowest = MinimumValue(v, n);
  return static_cast<int>(std::find(v, v + n, lowest) - v);
}

// The SAD kernels' arguments: the template and its step, its splat
// (SplatTemplate; the 16-lane kernels read only it), the left rows and their
// step, side, n, sad.
using SadFn = void (*)(const uint8_t*, size_t, const uint8_t*, const uint8_t*, size_t, int, int,
                       uint16_t*);

// The kernel, and whether it reads the splat.
struct SadKernel {
  SadFn fn;
  bool splat;
};
SadKernel ChooseSad(bool avx2, int side) {
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (avx2 && side == 7) return {SadOverDisparities7Mpsadbw, false};
  if (avx2) return {SadOverDisparitiesAvx2, true};
#else
  (void)avx2;
  (void)side;
#endif
  return {SadOverDisparities, true};
}

}  // namespace

PointRefinementResult RefineRegistrationByPoints(double shift_px, double roll_deg,
                                                 const PointRefinementOptions& o,
                                                 PointRefinementWorkspace& ws) {
  if (const std::string e = o.Check(); !e.empty())
    throw std::invalid_argument("PointRefinementOptions." + e);
  PointRefinementResult result;
  const cv::Mat& L = ws.left_green;
  if (L.empty()) throw std::invalid_argument("RefineRegistrationByPoints: call PrepareRegistrationPoints first");
  const int W = L.cols, H = L.rows, r = o.patch_radius, side = 2 * r + 1;
  const double area = static_cast<double>(side) * side, inv_area = 1.0 / area;
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  const double t = std::tan(roll_deg * kDegToRad);
  const double stretch = 1.0 / std::cos(roll_deg * kDegToRad) - 1.0;
  const int dmin = o.min_disparity_px;
  const int dmax = o.max_disparity_px >= 0
                       ? o.max_disparity_px
                       : std::max(dmin, static_cast<int>(o.max_disparity_fraction * W));
  const bool later_round = ws.rounds > 0;
  const LkSumsFn lk_sums = ChooseLkSums(ws.lanes, ws.avx2);
  ++ws.rounds;
  const bool predicted_by_points = later_round && ws.last_valid;
  ws.last_valid = false;
  ws.points.clear();
  ws.tasks.clear();
  // +32: the vector loops fill whole vectors past the range's end.
  ws.sad.resize(static_cast<size_t>(dmax - dmin + 1) + 32);
  const SadKernel sad_kernel = ChooseSad(ws.avx2, side);
  ws.splat.resize(static_cast<size_t>(side) * side * 16);

  for (PointCandidate& c : ws.candidates) {
    const bool narrow = c.searched;
    const bool had = c.matched;
    c.matched = false;
    c.searched = true;
    if (narrow && !had) continue;  // lost before: not found now either
    const int bx = c.x, by = c.y;

    // Coarse match: SAD along the predicted left row over the disparity
    // range (once matched, near the disparity found then).
    const double predicted = by + shift_px + t * (bx - cx) + stretch * (by - cy);
    const int predicted_row = static_cast<int>(std::lround(predicted));
    // The first round also searches rows near the prediction: a band
    // estimate thrown off by a near object (its parallax) can be a pixel or
    // two out at the outer columns. A later round predicts from the points
    // (within a few tenths of a pixel) and searches that row only.
    const int rows_around = predicted_by_points ? 0 : o.vertical_search_px;
    int lo = std::max(dmin, r - bx), hi = std::min(dmax, W - 1 - r - bx);
    if (narrow) {
      lo = std::max(lo, c.last_disparity - 2);
      hi = std::min(hi, c.last_disparity + 2);
    }
    if (lo > hi) continue;
    int best_d = 0, best_row = predicted_row;
    double best_frac = 0;
    unsigned best_sad = std::numeric_limits<unsigned>::max(), second = best_sad;
    const uint8_t* const tmpl = ws.right_green.ptr<uint8_t>(by - r) + bx - r;
    if (sad_kernel.splat) SplatTemplate(tmpl, ws.right_green.step[0], side, ws.splat.data());
    // One row's SAD over disparities [d_lo, d_hi]; the best so far replaced
    // when the row's minimum (first on ties) is lower, with (find_second)
    // the best outside +-1 of that minimum for the uniqueness test (a
    // narrow search keeps the predicted row's).
    const auto search_row = [&](int row0, int d_lo, int d_hi, bool find_second) {
      if (row0 - r < 0 || row0 + r > H - 1 || d_lo > d_hi) return;
      const int count = d_hi - d_lo + 1;
      // Lanes past d_hi read the padding: their sums are never looked at.
      sad_kernel.fn(tmpl, ws.right_green.step[0], ws.splat.data(), L.ptr<uint8_t>(row0 - r) + bx - r + d_lo,
                    L.step[0], side, count, ws.sad.data());
      const uint16_t* sad = ws.sad.data();
      const int row_best = MinimumIndex(sad, count);
      const unsigned row_min = sad[row_best];
      if (row_min >= best_sad) return;
      best_sad = row_min;
      best_d = row_best + d_lo;
      best_row = row0;
      if (find_second) {
        second = std::numeric_limits<unsigned>::max();
        if (row_best - 1 > 0 || row_best + 2 < count)
          second = MinimumValue(sad, count, std::max(0, row_best - 1), row_best + 2);
      }
      // The parabola through the minimum and its neighbours starts
      // Lucas-Kanade nearer (a fraction of a pixel saves an iteration).
      best_frac = 0;
      if (row_best > 0 && row_best + 1 < count) {
        const double a = sad[row_best - 1], b = sad[row_best], c2 = sad[row_best + 1];
        const double curvature = a - 2 * b + c2;
        if (curvature > 0) best_frac = std::clamp(0.5 * (a - c2) / curvature, -0.5, 0.5);
      }
    };
    if (o.around_disparity_px >= 0 && rows_around > 0) {
      // The predicted row over the whole range, then the rows around it
      // only near the disparity it found: a corner's SAD has its valley at
      // the right disparity a row off too (a shallower one), so the rows
      // around need not repeat the whole search, and its uniqueness is
      // judged on the predicted row.
      // (A predicted row too near the image's edge gives nothing: the
      // rows around are then searched over the whole range.)
      search_row(predicted_row, lo, hi, true);
      const bool centred = best_sad != std::numeric_limits<unsigned>::max();
      const int centre_d = best_d;
      for (int k = 1; k <= rows_around; ++k)
        for (const int row0 : {predicted_row - k, predicted_row + k}) {
          if (centred)
            search_row(row0, std::max(lo, centre_d - o.around_disparity_px),
                       std::min(hi, centre_d + o.around_disparity_px), false);
          else
            search_row(row0, lo, hi, true);
        }
    } else {
      for (int row0 = predicted_row - rows_around; row0 <= predicted_row + rows_around; ++row0)
        search_row(row0, lo, hi, true);
    }
    if (best_sad == std::numeric_limits<unsigned>::max()) continue;
    if (!narrow && second != std::numeric_limits<unsigned>::max() &&
        static_cast<double>(best_sad) >= o.uniqueness * static_cast<double>(second))
      continue;

    // Fine match: the translation by inverse-compositional Lucas-Kanade
    // (template gradients and Hessian fixed), the left patch normalised to
    // the template's mean and contrast each iteration (the cameras' gains
    // differ, thesis 4.4.1). The template was resampled on a grid turned by
    // the roll (PrepareRegistrationPoints), so the left patch is read on an
    // unrotated grid with one set of bilinear weights. A four-parameter
    // variant (adding a horizontal shear and scale for surfaces slanted in
    // depth) was measured worse: its bilinear-surface gradients are too
    // coarse on 7x7 patches.
    if (!c.has_template) {
      c.has_template = true;
#ifdef RAVEN_HAVE_AVX2_TARGET
      if (ws.avx2 && r == 3)
        c.template_ok = BuildTemplate7Avx2(ws.right_green, ws.template_cos, ws.template_sin,
                                           ws.lane_mask.data(), c, &ws.grad_x[c.offset],
                                           &ws.grad_y[c.offset]);
      else
#endif
        c.template_ok = BuildTemplate(ws.right_green, ws.template_cos, ws.template_sin, r, ws.lanes, c,
                                      &ws.grad_x[c.offset], &ws.grad_y[c.offset]);
    }
    if (!c.template_ok) continue;
    LkTask task;
    task.candidate = &c;
    task.best_d = best_d;
    task.dx = best_d + best_frac;
    task.dy = rows_around == 0 ? shift_px + t * (bx + best_d - cx) + stretch * (by - cy)
                               : best_row - by + (predicted - predicted_row);
    task.dy0 = task.dy;
    ws.tasks.push_back(task);
  }

  // One Lucas-Kanade iteration of a task; false once it has converged or
  // failed.
  const auto step = [&](LkTask& k) {
    const PointCandidate& c = *k.candidate;
    const double left_x = c.x + k.dx - r, top_y = c.y + k.dy - r;
    const int ix = static_cast<int>(std::floor(left_x)), iy = static_cast<int>(std::floor(top_y));
    // Reads columns ix..ix+side (the lanes past the patch land in the
    // padding) and rows iy..iy+side.
    if (ix < 0 || iy < 0 || ix + side > W - 1 || iy + side > H - 1) {
      k.ok = false;
      return false;
    }
    const PatchSums sums = lk_sums(L.ptr<uint8_t>(iy) + ix, L.step[0], static_cast<float>(left_x - ix),
                                   static_cast<float>(top_y - iy), &ws.grad_x[c.offset],
                                   &ws.grad_y[c.offset], ws.lane_mask.data(), side, ws.lanes);
    const float mean_i = sums.s * static_cast<float>(inv_area);
    const float var_i = sums.ss - sums.s * mean_i;
    if (!(var_i > 1e-3f * static_cast<float>(area))) {
      k.ok = false;
      return false;
    }
    const float gain = std::sqrt(static_cast<float>(c.variance) / var_i);
    // sum g e with e = (sample - mean_i) gain - (template - mean_t).
    const float bxs = gain * (sums.gxs - mean_i * static_cast<float>(c.sum_gx)) - static_cast<float>(c.gx_dev);
    const float bys = gain * (sums.gys - mean_i * static_cast<float>(c.sum_gy)) - static_cast<float>(c.gy_dev);
    const double inv_det = 1.0 / c.det;
    const double ux = inv_det * (c.hyy * bxs - c.hxy * bys);
    const double uy = inv_det * (-c.hxy * bxs + c.hxx * bys);
    k.dx -= ux;
    k.dy -= uy;
    if (std::abs(k.dy - k.dy0) > o.max_vertical_step_px || std::abs(k.dx - k.best_d) > 2.0) {
      k.ok = false;
      return false;
    }
    return !(std::abs(ux) < o.lk_tolerance_px && std::abs(uy) < o.lk_tolerance_px);
  };
  // Four points at a time, their iterations interleaved: each iteration
  // waits on the last (a chain of loads, sums, a square root and a
  // division), and four independent chains keep the core busy.
  constexpr size_t kInterleave = 4;
  for (size_t first = 0; first < ws.tasks.size(); first += kInterleave) {
    const size_t last = std::min(ws.tasks.size(), first + kInterleave);
    bool running[kInterleave] = {};
    for (size_t k = first; k < last; ++k) running[k - first] = true;
    for (int it = 0; it < o.lk_iterations; ++it) {
      bool any = false;
      for (size_t k = first; k < last; ++k)
        if (running[k - first]) {
          running[k - first] = step(ws.tasks[k]);
          any = any || running[k - first];
        }
      if (!any) break;
    }
  }
  for (const LkTask& k : ws.tasks) {
    if (!k.ok) continue;
    PointCandidate& c = *k.candidate;
    c.matched = true;
    c.last_disparity = static_cast<int>(std::lround(k.dx));
    RegistrationPoint p;
    p.right = {static_cast<double>(c.x), static_cast<double>(c.y)};
    p.left = {c.x + k.dx, c.y + k.dy};
    ws.points.push_back(p);
  }
  result.points = static_cast<int>(ws.points.size());
  if (result.points < o.min_points) return result;

  // Robust line through the vertical offsets against the left column.
  const size_t n = ws.points.size();
  ws.residuals.assign(n, 0.0);
  ws.weights.assign(n, 1.0);
  std::vector<double>& v = ws.offsets;  // offsets, second-order term removed
  v.resize(n);
  for (size_t k = 0; k < n; ++k)
    v[k] = ws.points[k].left.y - ws.points[k].right.y - stretch * (ws.points[k].right.y - cy);
  Fit fit;
  for (int pass = 0; pass < 2; ++pass) {
    for (int irls = 0; irls < 6; ++irls) {
      fit = WeightedLine(ws.points, v, ws.weights, cx);
      if (!fit.ok) return result;
      for (size_t k = 0; k < n; ++k) {
        if (pass == 1 && ws.weights[k] == 0) continue;
        const double e = std::abs(v[k] - (fit.intercept + fit.slope * (ws.points[k].left.x - cx)));
        ws.residuals[k] = e;
        ws.weights[k] = e <= o.huber_px ? 1.0 : o.huber_px / e;
      }
    }
    // Drop the outliers and fit again.
    for (size_t k = 0; k < n; ++k)
      if (ws.residuals[k] > o.outlier_px) ws.weights[k] = 0;
  }
  fit = WeightedLine(ws.points, v, ws.weights, cx);
  if (!fit.ok) return result;
  double su = 0, suu = 0;
  int inliers = 0;
  for (size_t k = 0; k < n; ++k) {
    ws.points[k].inlier = ws.weights[k] > 0;
    if (!ws.points[k].inlier) continue;
    ++inliers;
    su += ws.points[k].left.x;
    suu += ws.points[k].left.x * ws.points[k].left.x;
    ws.residuals[inliers - 1] =
        std::abs(v[k] - (fit.intercept + fit.slope * (ws.points[k].left.x - cx)));
  }
  result.inliers = inliers;
  if (inliers < o.min_points) return result;
  std::nth_element(ws.residuals.begin(), ws.residuals.begin() + inliers / 2,
                   ws.residuals.begin() + inliers);
  result.residual_px = 1.4826 * ws.residuals[inliers / 2];
  const double mean_u = su / inliers;
  result.column_spread = std::sqrt(std::max(0.0, suu / inliers - mean_u * mean_u)) / W;
  result.shift_px = fit.intercept;
  result.roll_deg = std::atan(fit.slope) / kDegToRad;
  // Points bunched in a few columns cannot tell the roll.
  result.valid = result.column_spread >= 0.15;
  ws.last_valid = result.valid;
  return result;
}

}  // namespace raven
