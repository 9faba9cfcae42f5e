#include "raven/recognition/signature.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/core/cpu_features.h"

#ifdef RAVEN_HAVE_AVX2_TARGET
#include <immintrin.h>
#endif

namespace raven::recognition {
namespace {

constexpr double kSqrt2 = 1.41421356237309504880;

// ---- Lane abstraction: the kernels below run on one float (a single plane)
// or on OpenCV's 4-lane universal-intrinsics vector, one plane per lane (B,
// G, R and the unused mask lane), so the three colour planes cost about what
// one does. Without SIMD, OpenCV's intrinsics fall back to plain C++.
template <typename V>
struct Lanes;

template <>
struct Lanes<float> {
  static constexpr int kCount = 1;
  static float Splat(float x) { return x; }
  static float Load(const float* p) { return *p; }
  static float Sqrt(float x) { return std::sqrt(x); }
  static float Max(float a, float b) { return a > b ? a : b; }
  static void Store(float* p, float v) { *p = v; }
};

template <>
struct Lanes<cv::v_float32x4> {
  static constexpr int kCount = 4;
  static cv::v_float32x4 Splat(float x) { return cv::v_setall_f32(x); }
  static cv::v_float32x4 Load(const float* p) { return cv::v_load(p); }
  static cv::v_float32x4 Sqrt(const cv::v_float32x4& x) { return cv::v_sqrt(x); }
  static cv::v_float32x4 Max(const cv::v_float32x4& a, const cv::v_float32x4& b) {
    return cv::v_max(a, b);
  }
  static void Store(float* p, const cv::v_float32x4& v) { cv::v_store(p, v); }
};

// e^{-2 pi i m / 16} = kCos16[m] - i kSin16[m], m = 0..7: every twiddle of
// the FFTs of length 2..16 is one of these.
constexpr float kCos16[8] = {1.0f,          0.923879533f,  0.707106781f,  0.382683432f,
                             0.0f,          -0.382683432f, -0.707106781f, -0.923879533f};
constexpr float kSin16[8] = {0.0f,         0.382683432f, 0.707106781f, 0.923879533f,
                             1.0f,         0.923879533f, 0.707106781f, 0.382683432f};

constexpr int BitReversed(int i, int n) {
  int r = 0;
  for (int bit = 1; bit < n; bit <<= 1) {
    r = (r << 1) | (i & 1);
    i >>= 1;
  }
  return r;
}

// In-place radix-2 decimation-in-time complex FFT of compile-time length N:
// X[k] = sum_n x[n] e^{-2 pi i k n / N}.
template <typename V, int N>
inline void Fft(V* re, V* im) {
  static_assert(N >= 2 && N <= 16 && (N & (N - 1)) == 0, "FFT length must be 2, 4, 8 or 16");
  using L = Lanes<V>;
  for (int i = 0; i < N; ++i) {
    const int j = BitReversed(i, N);
    if (i < j) {
      std::swap(re[i], re[j]);
      std::swap(im[i], im[j]);
    }
  }
  for (int len = 2; len <= N; len <<= 1) {
    const int half = len / 2, step = 16 / len;
    for (int start = 0; start < N; start += len) {
      for (int k = 0; k < half; ++k) {
        const int a = start + k, b = a + half;
        V tr, ti;
        if (k == 0) {  // twiddle 1: no multiply
          tr = re[b];
          ti = im[b];
        } else {
          const V c = L::Splat(kCos16[k * step]), s = L::Splat(kSin16[k * step]);
          tr = re[b] * c + im[b] * s;
          ti = im[b] * c - re[b] * s;
        }
        re[b] = re[a] - tr;
        im[b] = im[a] - ti;
        re[a] = re[a] + tr;
        im[a] = im[a] + ti;
      }
    }
  }
}

// Per tile size R: the weights m_k sqrt(j'^2 + k'^2) and m_k of eq. 3-20 for
// the half spectrum k = 0..R/2 that a real tile needs (j' = the signed
// frequency of j, |j'| = min(j, R - j)). |C_{j,R-k}| = |C_{R-j,k}| for real
// input and the weight is symmetric too, so the full double sum equals the
// half sum with multiplicity m_k = 2 for 0 < k < R/2 and 1 otherwise.
template <int R>
struct SpectrumWeights {
  float radial[R][R / 2 + 1];  // m_k * sqrt(j'^2 + k'^2)
  float count[R / 2 + 1];      // m_k
  SpectrumWeights() {
    for (int k = 0; k <= R / 2; ++k) {
      count[k] = (k == 0 || k == R / 2) ? 1.0f : 2.0f;
      for (int j = 0; j < R; ++j) {
        const int sj = std::min(j, R - j), sk = k;
        radial[j][k] = count[k] * static_cast<float>(std::sqrt(double(sj * sj + sk * sk)));
      }
    }
  }
};

template <int R>
const SpectrumWeights<R>& WeightsFor() {
  static const SpectrumWeights<R> weights;
  return weights;
}

// eq. 3-20 for the R x R tile at (x0, y0) of a plane `width` pixels wide
// with L::kCount floats per pixel (lanes = planes). The row pass transforms
// two real rows with one complex FFT (row y in the real part, row y+1 in
// the imaginary part) and separates them by symmetry; the column pass
// transforms the R/2 + 1 columns of the half spectrum. The separation
// leaves every coefficient doubled, which F (a ratio) does not see.
template <typename V, int R>
V TileNominalFrequency(const float* data, int width, int x0, int y0) {
  using L = Lanes<V>;
  constexpr int H = R / 2 + 1;
  const SpectrumWeights<R>& w = WeightsFor<R>();
  V g_re[R][H], g_im[R][H];
  for (int y = 0; y < R; y += 2) {
    V re[R], im[R];
    const float* row0 = data + (static_cast<size_t>(y0 + y) * width + x0) * L::kCount;
    const float* row1 = row0 + static_cast<size_t>(width) * L::kCount;
    for (int x = 0; x < R; ++x) {
      re[x] = L::Load(row0 + x * L::kCount);
      im[x] = L::Load(row1 + x * L::kCount);
    }
    Fft<V, R>(re, im);
    for (int k = 0; k < H; ++k) {
      const int nk = (R - k) % R;
      // Z = X_y + i X_{y+1}: 2 X_y[k] = Z[k] + conj Z[-k], 2i X_{y+1}[k] = Z[k] - conj Z[-k].
      g_re[y][k] = re[k] + re[nk];
      g_im[y][k] = im[k] - im[nk];
      g_re[y + 1][k] = im[k] + im[nk];
      g_im[y + 1][k] = re[nk] - re[k];
    }
  }
  V num = L::Splat(0.0f), den = L::Splat(0.0f);
  for (int k = 0; k < H; ++k) {
    V re[R], im[R];
    for (int y = 0; y < R; ++y) {
      re[y] = g_re[y][k];
      im[y] = g_im[y][k];
    }
    Fft<V, R>(re, im);
    const V count = L::Splat(w.count[k]);
    for (int j = 0; j < R; ++j) {
      const V magnitude = L::Sqrt(re[j] * re[j] + im[j] * im[j]);
      num = num + magnitude * L::Splat(w.radial[j][k]);
      den = den + magnitude * count;
    }
  }
  // A tile whose spectrum is all zero has num = 0: F = 0 by the max.
  const V scaled = den * L::Splat(static_cast<float>(R / kSqrt2));
  return num / L::Max(scaled, L::Splat(1e-30f));
}

template <typename V>
V TileFrequencyDispatch(int r, const float* data, int width, int x0, int y0) {
  switch (r) {
    case 16: return TileNominalFrequency<V, 16>(data, width, x0, y0);
    case 8: return TileNominalFrequency<V, 8>(data, width, x0, y0);
    case 4: return TileNominalFrequency<V, 4>(data, width, x0, y0);
    case 2: return TileNominalFrequency<V, 2>(data, width, x0, y0);
    default: throw std::logic_error("signature: unsupported tile size " + std::to_string(r));
  }
}

SignatureLayout MakeLayout(AspectClass aspect) {
  SignatureLayout layout;
  layout.aspect = aspect;
  const int e = static_cast<int>(aspect) - static_cast<int>(AspectClass::kSquare);  // log2(w / h)
  layout.width_px = e >= 0 ? kSignatureSizePx : kSignatureSizePx >> -e;
  layout.height_px = e <= 0 ? kSignatureSizePx : kSignatureSizePx >> e;
  int tile = std::min(layout.width_px, layout.height_px);
  while (tile >= kMinTilePx) {
    SignatureLevel level;
    level.tile_px = tile;
    level.tiles_x = layout.width_px / tile;
    level.tiles_y = layout.height_px / tile;
    level.first_tile = layout.total_tiles;
    level.scale = 0;
    while (ScaleTilePx(level.scale) != tile) ++level.scale;
    layout.total_tiles += level.tiles();
    layout.levels.push_back(level);
    tile /= 2;
  }
  return layout;
}

// Resampling taps of one axis: n_in source samples to n_out. See
// WarpWindow's comment for the two regimes.
void BuildTaps(int n_in, int n_out, std::vector<int>& first, std::vector<int>& count,
               std::vector<float>& weight) {
  first.resize(n_out);
  count.resize(n_out);
  weight.clear();
  const double scale = static_cast<double>(n_in) / n_out;
  for (int i = 0; i < n_out; ++i) {
    if (scale <= 1.0) {
      // Enlarging: bilinear between the two nearest source centres.
      const double c = (i + 0.5) * scale - 0.5;
      int i0 = static_cast<int>(std::floor(c));
      double f = c - i0;
      if (i0 < 0) {
        i0 = 0;
        f = 0.0;
      }
      if (i0 >= n_in - 1) {
        i0 = n_in - 1;
        f = 0.0;
      }
      first[i] = i0;
      if (f > 0.0) {
        count[i] = 2;
        weight.push_back(static_cast<float>(1.0 - f));
        weight.push_back(static_cast<float>(f));
      } else {
        count[i] = 1;
        weight.push_back(1.0f);
      }
    } else {
      // Shrinking: the exact area of [i, i+1) * scale over the source pixels.
      const double lo = i * scale, hi = (i + 1) * scale;
      const int p0 = static_cast<int>(std::floor(lo));
      const int p1 = std::min(n_in - 1, static_cast<int>(std::ceil(hi)) - 1);
      first[i] = p0;
      count[i] = p1 - p0 + 1;
      for (int p = p0; p <= p1; ++p) {
        const double overlap = std::min(hi, p + 1.0) - std::max(lo, static_cast<double>(p));
        weight.push_back(static_cast<float>(overlap / scale));
      }
    }
  }
}

void CheckInputs(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box) {
  if (image.type() != CV_8UC3)
    throw std::invalid_argument("signature: image must be CV_8UC3 (BGR), got type " +
                                std::to_string(image.type()));
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != image.size()))
    throw std::invalid_argument("signature: mask must be empty or CV_8UC1 of the image's size");
  if (box.width < 1 || box.height < 1 || box.x < 0 || box.y < 0 || box.x + box.width > image.cols ||
      box.y + box.height > image.rows)
    throw std::invalid_argument("signature: box [" + std::to_string(box.x) + ", " +
                                std::to_string(box.y) + ", " + std::to_string(box.width) + ", " +
                                std::to_string(box.height) + "] is empty or not inside the " +
                                std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                                " image");
}

// Mean mask coverage (lane 3 of the warped window) per tile.
void TileCoverage(const SignatureLayout& layout, const std::vector<float>& warped,
                  std::vector<float>& coverage) {
  coverage.resize(layout.total_tiles);
  for (const SignatureLevel& level : layout.levels) {
    const float inv = 1.0f / static_cast<float>(level.tile_px * level.tile_px);
    for (int ty = 0; ty < level.tiles_y; ++ty)
      for (int tx = 0; tx < level.tiles_x; ++tx) {
        float sum = 0.0f;
        for (int y = 0; y < level.tile_px; ++y)
          for (int x = 0; x < level.tile_px; ++x)
            sum += warped[(static_cast<size_t>(ty * level.tile_px + y) * layout.width_px +
                           tx * level.tile_px + x) * 4 + 3];
        // Clamped: the area weights of the warp sum to 1 only to float
        // rounding, so a fully covered tile can come out an ulp above 1.
        coverage[level.first_tile + ty * level.tiles_x + tx] = std::min(1.0f, sum * inv);
      }
  }
}

// Per tile of every level, the sums of the warped window's four lanes (B, G,
// R and the mask coverage), 4 floats per tile: the finest level's from its
// pixels, each coarser tile's from its four children (every level halves
// the tile, Figure 3.14), so each pixel is read once and the sums run four
// lanes wide. (Per-tile sums, as the reference signature and TileCoverage
// take them, read every pixel once per level in scalar chains: at hd
// sizes a fifth of the signature's time.)
void TileLaneSums(const SignatureLayout& layout, const std::vector<float>& warped, std::vector<float>& sums) {
  sums.resize(static_cast<size_t>(layout.total_tiles) * 4);
  const SignatureLevel& finest = layout.levels.back();
  const int p = finest.tile_px;
  for (int ty = 0; ty < finest.tiles_y; ++ty)
    for (int tx = 0; tx < finest.tiles_x; ++tx) {
      cv::v_float32x4 acc = cv::v_setzero_f32();
      for (int y = 0; y < p; ++y) {
        const float* row = warped.data() + (static_cast<size_t>(ty * p + y) * layout.width_px + tx * p) * 4;
        for (int x = 0; x < p; ++x) acc = acc + cv::v_load(row + 4 * x);
      }
      cv::v_store(sums.data() + static_cast<size_t>(finest.first_tile + ty * finest.tiles_x + tx) * 4, acc);
    }
  for (size_t l = layout.levels.size() - 1; l-- > 0;) {
    const SignatureLevel& level = layout.levels[l];
    const SignatureLevel& child = layout.levels[l + 1];
    for (int ty = 0; ty < level.tiles_y; ++ty)
      for (int tx = 0; tx < level.tiles_x; ++tx) {
        const float* c0 = sums.data() + static_cast<size_t>(child.first_tile + 2 * ty * child.tiles_x + 2 * tx) * 4;
        const float* c1 = c0 + static_cast<size_t>(child.tiles_x) * 4;
        const cv::v_float32x4 acc =
            (cv::v_load(c0) + cv::v_load(c0 + 4)) + (cv::v_load(c1) + cv::v_load(c1 + 4));
        cv::v_store(sums.data() + static_cast<size_t>(level.first_tile + ty * level.tiles_x + tx) * 4, acc);
      }
  }
}

}  // namespace

double AspectRatio(AspectClass aspect) {
  return std::ldexp(1.0, static_cast<int>(aspect) - static_cast<int>(AspectClass::kSquare));
}

std::string AspectClassName(AspectClass aspect) {
  switch (aspect) {
    case AspectClass::kQuarter: return "1/4";
    case AspectClass::kHalf: return "1/2";
    case AspectClass::kSquare: return "1";
    case AspectClass::kDouble: return "2";
    case AspectClass::kQuadruple: return "4";
  }
  return "?";
}

std::optional<AspectClass> ParseAspectClass(std::string_view name) {
  for (int c = 0; c < kNumAspectClasses; ++c)
    if (name == AspectClassName(static_cast<AspectClass>(c))) return static_cast<AspectClass>(c);
  return std::nullopt;
}

AspectClass ClassifyAspect(int width_px, int height_px) {
  if (width_px < 1 || height_px < 1)
    throw std::invalid_argument("ClassifyAspect: width and height must be >= 1 px, got " +
                                std::to_string(width_px) + "x" + std::to_string(height_px));
  // Integer comparisons against the boundaries ratio = 2^(e + 1/2): w/h >
  // 2^(e+1/2) <=> w^2 > 2^(2e+1) h^2, exact for any box size.
  const double w2 = static_cast<double>(width_px) * width_px;
  const double h2 = static_cast<double>(height_px) * height_px;
  int e = 0;
  if (w2 > 2.0 * h2) e = w2 > 8.0 * h2 ? 2 : 1;
  else if (h2 > 2.0 * w2) e = h2 > 8.0 * w2 ? -2 : -1;
  return static_cast<AspectClass>(e + static_cast<int>(AspectClass::kSquare));
}

const SignatureLayout& LayoutFor(AspectClass aspect) {
  static const std::array<SignatureLayout, kNumAspectClasses> layouts = [] {
    std::array<SignatureLayout, kNumAspectClasses> all;
    for (int c = 0; c < kNumAspectClasses; ++c) all[c] = MakeLayout(static_cast<AspectClass>(c));
    return all;
  }();
  const int c = static_cast<int>(aspect);
  if (c < 0 || c >= kNumAspectClasses)
    throw std::invalid_argument("LayoutFor: unknown aspect class " + std::to_string(c));
  return layouts[c];
}

std::string SignaturePlanesName(SignaturePlanes planes) {
  return planes == SignaturePlanes::kBgr ? "bgr" : "gray";
}

std::optional<SignaturePlanes> ParseSignaturePlanes(std::string_view name) {
  if (name == "bgr") return SignaturePlanes::kBgr;
  if (name == "gray") return SignaturePlanes::kGray;
  return std::nullopt;
}

std::string SignatureOptions::Check() const {
  if (planes != SignaturePlanes::kBgr && planes != SignaturePlanes::kGray)
    return "planes: must be bgr or gray";
  return {};
}

namespace {

// acc[k] += weight * src[k] for k < n: bytes to floats, 16 at a time.
void AccumulateBytes(const uint8_t* src, int n, float weight, float* acc) {
  int k = 0;
#if CV_SIMD128
  const cv::v_float32x4 w = cv::v_setall_f32(weight);
  for (; k + 16 <= n; k += 16) {
    cv::v_uint16x8 lo, hi;
    cv::v_expand(cv::v_load(src + k), lo, hi);
    cv::v_uint32x4 q[4];
    cv::v_expand(lo, q[0], q[1]);
    cv::v_expand(hi, q[2], q[3]);
    for (int i = 0; i < 4; ++i) {
      float* a = acc + k + 4 * i;
      cv::v_store(a, cv::v_fma(cv::v_cvt_f32(cv::v_reinterpret_as_s32(q[i])), w, cv::v_load(a)));
    }
  }
#endif
  for (; k < n; ++k) acc[k] += weight * src[k];
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// The same 16 bytes at a time in 8-lane halves with fused multiply-adds
// (cpu_features.h): the warp's vertical pass reads every box pixel, at hd
// sizes (83 px signs) the signature's largest single loop.
RAVEN_TARGET_AVX2 void AccumulateBytesAvx2(const uint8_t* src, int n, float weight, float* acc) {
  int k = 0;
  const __m256 w = _mm256_set1_ps(weight);
  for (; k + 16 <= n; k += 16) {
    const __m128i bytes = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + k));
    const __m256 lo = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(bytes));
    const __m256 hi = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_srli_si128(bytes, 8)));
    _mm256_storeu_ps(acc + k, _mm256_fmadd_ps(lo, w, _mm256_loadu_ps(acc + k)));
    _mm256_storeu_ps(acc + k + 8, _mm256_fmadd_ps(hi, w, _mm256_loadu_ps(acc + k + 8)));
  }
  for (; k < n; ++k) acc[k] += weight * src[k];
}
#endif

using AccumulateBytesFn = void (*)(const uint8_t*, int, float, float*);
AccumulateBytesFn BestAccumulateBytes() {
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (CpuHasAvx2Fma()) return AccumulateBytesAvx2;
#endif
  return AccumulateBytes;
}

}  // namespace

void WarpWindow(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box,
                AspectClass aspect, SignatureWorkspace& ws) {
  CheckInputs(image, mask, box);
  const SignatureLayout& layout = LayoutFor(aspect);
  const int out_w = layout.width_px, out_h = layout.height_px;
  BuildTaps(box.width, out_w, ws.first_x, ws.count_x, ws.weight_x);
  BuildTaps(box.height, out_h, ws.first_y, ws.count_y, ws.weight_y);
  const bool has_mask = !mask.empty();
  const int n = 3 * box.width;

  // Vertical pass first, on the bytes: out_h rows of the box's width (B, G,
  // R interleaved, and the mask), vectorised. It is the pass that reads
  // every box pixel; the horizontal one then reads only out_h rows. (The
  // other order read a 83-pixel box 16 times more in scalar code: at hd
  // sizes the warp was half the signature's time.)
  static const AccumulateBytesFn accumulate = BestAccumulateBytes();
  ws.rows.assign(static_cast<size_t>(out_h) * n, 0.0f);
  ws.mask_rows.assign(has_mask ? static_cast<size_t>(out_h) * box.width : 0, 0.0f);
  size_t t = 0;
  for (int j = 0; j < out_h; ++j) {
    float* acc = ws.rows.data() + static_cast<size_t>(j) * n;
    float* macc = has_mask ? ws.mask_rows.data() + static_cast<size_t>(j) * box.width : nullptr;
    for (int k = 0; k < ws.count_y[j]; ++k, ++t) {
      const int y = box.y + ws.first_y[j] + k;
      accumulate(image.ptr<uint8_t>(y) + 3 * box.x, n, ws.weight_y[t], acc);
      if (macc) accumulate(mask.ptr<uint8_t>(y) + box.x, box.width, ws.weight_y[t] * (1.0f / 255.0f), macc);
    }
  }
  // Without a mask the coverage is the product of the two passes' weight
  // sums (1 up to rounding).
  std::vector<float>& sum_x = ws.weight_sum_x;
  sum_x.assign(out_w, 0.0f);
  for (int i = 0, tx = 0; i < out_w; ++i)
    for (int k = 0; k < ws.count_x[i]; ++k, ++tx) sum_x[i] += ws.weight_x[tx];
  // Horizontal pass.
  ws.warped.resize(static_cast<size_t>(out_w) * out_h * 4);
  t = 0;
  for (int j = 0; j < out_h; ++j) {
    float sum_y = 0.0f;
    for (int k = 0; k < ws.count_y[j]; ++k, ++t) sum_y += ws.weight_y[t];
    const float* acc = ws.rows.data() + static_cast<size_t>(j) * n;
    const float* macc = has_mask ? ws.mask_rows.data() + static_cast<size_t>(j) * box.width : nullptr;
    float* dst = ws.warped.data() + static_cast<size_t>(j) * out_w * 4;
    size_t tx = 0;
    for (int i = 0; i < out_w; ++i) {
      float b = 0, g = 0, r = 0, m = 0;
      for (int k = 0; k < ws.count_x[i]; ++k, ++tx) {
        const int x = ws.first_x[i] + k;
        const float wgt = ws.weight_x[tx];
        b += wgt * acc[3 * x];
        g += wgt * acc[3 * x + 1];
        r += wgt * acc[3 * x + 2];
        if (macc) m += wgt * macc[x];
      }
      dst[4 * i] = b;
      dst[4 * i + 1] = g;
      dst[4 * i + 2] = r;
      dst[4 * i + 3] = macc ? m : sum_x[i] * sum_y;
    }
  }
}

void ComputeSignature(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box,
                      const SignatureOptions& options, SignatureWorkspace& ws, Signature& out) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("signature options: " + e);
  CheckInputs(image, mask, box);
  const AspectClass aspect = ClassifyAspect(box.width, box.height);
  const SignatureLayout& layout = LayoutFor(aspect);
  WarpWindow(image, mask, box, aspect, ws);
  out.aspect = aspect;
  out.planes = options.planes;
  out.chromaticity = options.chromaticity;
  TileLaneSums(layout, ws.warped, ws.tile_sums);
  out.coverage.resize(layout.total_tiles);
  for (const SignatureLevel& level : layout.levels) {
    const float inv = 1.0f / static_cast<float>(level.tile_px * level.tile_px);
    for (int t = level.first_tile; t < level.first_tile + level.tiles(); ++t)
      // Clamped as in TileCoverage.
      out.coverage[t] = std::min(1.0f, ws.tile_sums[4 * static_cast<size_t>(t) + 3] * inv);
  }

  const int planes = PlaneCount(options.planes);
  const int per_tile = ValuesPerTile(options.planes, options.chromaticity);
  out.values.resize(static_cast<size_t>(layout.total_tiles) * per_tile);
  if (options.planes == SignaturePlanes::kBgr) {
    alignas(16) float lanes[4];
    for (const SignatureLevel& level : layout.levels)
      for (int ty = 0; ty < level.tiles_y; ++ty)
        for (int tx = 0; tx < level.tiles_x; ++tx) {
          const cv::v_float32x4 f = TileFrequencyDispatch<cv::v_float32x4>(
              level.tile_px, ws.warped.data(), layout.width_px, tx * level.tile_px,
              ty * level.tile_px);
          cv::v_store(lanes, f);
          float* dst = out.values.data() + static_cast<size_t>(level.first_tile + ty * level.tiles_x + tx) * per_tile;
          dst[0] = lanes[0];
          dst[1] = lanes[1];
          dst[2] = lanes[2];
        }
  } else {
    const size_t pixels = static_cast<size_t>(layout.width_px) * layout.height_px;
    ws.gray.resize(pixels);
    for (size_t p = 0; p < pixels; ++p)
      ws.gray[p] = (ws.warped[4 * p] + ws.warped[4 * p + 1] + ws.warped[4 * p + 2]) * (1.0f / 3.0f);
    for (const SignatureLevel& level : layout.levels)
      for (int ty = 0; ty < level.tiles_y; ++ty)
        for (int tx = 0; tx < level.tiles_x; ++tx)
          out.values[static_cast<size_t>(level.first_tile + ty * level.tiles_x + tx) * per_tile] =
              TileFrequencyDispatch<float>(level.tile_px, ws.gray.data(), layout.width_px, tx * level.tile_px,
                                           ty * level.tile_px);
  }
  if (options.chromaticity)
    for (int t = 0; t < layout.total_tiles; ++t) {
      // (sum B, sum R) / sum (B + G + R); neutral 1/3 for a black tile.
      const float* sum = ws.tile_sums.data() + 4 * static_cast<size_t>(t);
      float* dst = out.values.data() + static_cast<size_t>(t) * per_tile + planes;
      const float all = sum[0] + sum[1] + sum[2];
      if (!(all > 1e-6f)) {
        dst[0] = dst[1] = 1.0f / 3.0f;
      } else {
        dst[0] = sum[0] / all;
        dst[1] = sum[2] / all;
      }
    }
}

double NominalFrequencyReference(const float* tile, int r, int stride, int step) {
  if (r < 2 || (r & (r - 1)) != 0)
    throw std::invalid_argument("NominalFrequencyReference: r must be a power of two >= 2, got " +
                                std::to_string(r));
  double num = 0.0, den = 0.0;
  // j, k = -r/2+1 .. r/2 as the equation writes them.
  for (int j = -r / 2 + 1; j <= r / 2; ++j)
    for (int k = -r / 2 + 1; k <= r / 2; ++k) {
      std::complex<double> c = 0.0;
      for (int y = 0; y < r; ++y)
        for (int x = 0; x < r; ++x) {
          const double angle = -2.0 * M_PI * (static_cast<double>(j) * y + static_cast<double>(k) * x) / r;
          c += static_cast<double>(tile[y * stride + x * step]) * std::polar(1.0, angle);
        }
      const double magnitude = std::abs(c);
      num += std::sqrt(static_cast<double>(j * j + k * k)) * magnitude;
      den += magnitude;
    }
  // Round-off leaves |C| ~ 1e-13 where the spectrum is exactly zero; a
  // tile that is zero everywhere has F = 0 by definition.
  if (!(den > 1e-9)) return 0.0;
  return num / (r / kSqrt2 * den);
}

Signature ComputeSignatureReference(const cv::Mat& image, const cv::Mat& mask, const cv::Rect& box,
                                    const SignatureOptions& options) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("signature options: " + e);
  CheckInputs(image, mask, box);
  Signature out;
  out.aspect = ClassifyAspect(box.width, box.height);
  out.planes = options.planes;
  out.chromaticity = options.chromaticity;
  const SignatureLayout& layout = LayoutFor(out.aspect);
  SignatureWorkspace ws;
  WarpWindow(image, mask, box, out.aspect, ws);
  TileCoverage(layout, ws.warped, out.coverage);
  const int planes = PlaneCount(options.planes);
  const int w = layout.width_px;
  std::vector<float> gray(static_cast<size_t>(w) * layout.height_px);
  for (size_t p = 0; p < gray.size(); ++p)
    gray[p] = (ws.warped[4 * p] + ws.warped[4 * p + 1] + ws.warped[4 * p + 2]) / 3.0f;
  const int per_tile = ValuesPerTile(options.planes, options.chromaticity);
  out.values.assign(static_cast<size_t>(layout.total_tiles) * per_tile, 0.0f);
  for (const SignatureLevel& level : layout.levels)
    for (int ty = 0; ty < level.tiles_y; ++ty)
      for (int tx = 0; tx < level.tiles_x; ++tx) {
        const int tile = level.first_tile + ty * level.tiles_x + tx;
        const size_t origin = static_cast<size_t>(ty * level.tile_px) * w + tx * level.tile_px;
        for (int p = 0; p < planes; ++p) {
          const double f = options.planes == SignaturePlanes::kBgr
                               ? NominalFrequencyReference(ws.warped.data() + 4 * origin + p,
                                                           level.tile_px, 4 * w, 4)
                               : NominalFrequencyReference(gray.data() + origin, level.tile_px, w, 1);
          out.values[static_cast<size_t>(tile) * per_tile + p] = static_cast<float>(f);
        }
        if (options.chromaticity) {
          double sum[3] = {0.0, 0.0, 0.0};
          for (int y = 0; y < level.tile_px; ++y)
            for (int x = 0; x < level.tile_px; ++x)
              for (int c = 0; c < 3; ++c) sum[c] += ws.warped[4 * (origin + static_cast<size_t>(y) * w + x) + c];
          const double total = sum[0] + sum[1] + sum[2];
          float* dst = out.values.data() + static_cast<size_t>(tile) * per_tile + planes;
          dst[0] = static_cast<float>(total > 1e-6 ? sum[0] / total : 1.0 / 3.0);
          dst[1] = static_cast<float>(total > 1e-6 ? sum[2] / total : 1.0 / 3.0);
        }
      }
  return out;
}

}  // namespace raven::recognition
