#include "raven/cluster/window_fit.h"

#include "raven/cluster/histogram_zoom.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/core/bgr_planes_avx2.h"
#include "raven/core/cpu_features.h"

namespace raven {
namespace {

struct Bgr {
  int b = 0, g = 0, r = 0;
};

inline Bgr At(const cv::Mat& image, int x, int y) {
  const uint8_t* p = image.ptr<uint8_t>(y) + 3 * x;
  return {p[0], p[1], p[2]};
}

// Squared colour distance (eq. 3-1 before the root), integer units.
inline int Distance2(const Bgr& a, const Bgr& b) {
  const int db = a.b - b.b, dg = a.g - b.g, dr = a.r - b.r;
  return db * db + dg * dg + dr * dr;
}

// Mean colours of the eight half-sides of the border ring of s (step 2).
// Fewer than eight when a side is shorter than two pixels.
int RingColours(const cv::Mat& image, const cv::Rect& s, std::array<Bgr, 8>& out) {
  int n = 0;
  const auto mean_of = [&](int x0, int y0, int dx, int dy, int count) {
    if (count <= 0) return;
    int64_t b = 0, g = 0, r = 0;
    for (int i = 0; i < count; ++i) {
      const Bgr c = At(image, x0 + i * dx, y0 + i * dy);
      b += c.b;
      g += c.g;
      r += c.r;
    }
    out[n++] = {static_cast<int>(b / count), static_cast<int>(g / count),
                static_cast<int>(r / count)};
  };
  const int x0 = s.x, y0 = s.y, x1 = s.x + s.width - 1, y1 = s.y + s.height - 1;
  const int hw = s.width / 2, hh = s.height / 2;
  mean_of(x0, y0, 1, 0, hw);                  // top, left half
  mean_of(x0 + hw, y0, 1, 0, s.width - hw);   // top, right half
  mean_of(x0, y1, 1, 0, hw);                  // bottom
  mean_of(x0 + hw, y1, 1, 0, s.width - hw);
  mean_of(x0, y0, 0, 1, hh);                  // left
  mean_of(x0, y0 + hh, 0, 1, s.height - hh);
  mean_of(x1, y0, 0, 1, hh);                  // right
  mean_of(x1, y0 + hh, 0, 1, s.height - hh);
  return n;
}

// The background colours as eight lanes of floats (exact: squared
// distances are integers below 2^24), the missing ones repeating the
// first: the nearest of them is found with two 4-lane vectors, not eight
// scalar distances - the seed search and the hybrid fill ask for it for
// every pixel they test.
struct BackgroundColours {
  alignas(32) float b[8], g[8], r[8];
  BackgroundColours(const std::array<Bgr, 8>& ring, int n) {
    for (int k = 0; k < 8; ++k) {
      const Bgr& c = ring[k < n ? k : 0];
      b[k] = static_cast<float>(c.b);
      g[k] = static_cast<float>(c.g);
      r[k] = static_cast<float>(c.r);
    }
  }
  // The squared distance (eq. 3-1 before the root) to the nearest: both
  // halves of the eight lanes at once where the build has 4-lane vectors
  // (the same float operations per lane as the scalar loop, so the same
  // result).
  float Nearest2(const uint8_t* p) const {
    const float cb = p[0], cg = p[1], cr = p[2];
#if CV_SIMD128
    const cv::v_float32x4 vb = cv::v_setall_f32(cb), vg = cv::v_setall_f32(cg),
                          vr = cv::v_setall_f32(cr);
    const auto half = [&](int k) {
      const cv::v_float32x4 db = vb - cv::v_load(b + k), dg = vg - cv::v_load(g + k),
                            dr = vr - cv::v_load(r + k);
      return (db * db + dg * dg) + dr * dr;
    };
    return cv::v_reduce_min(cv::v_min(half(0), half(4)));
#else
    float d[8];
    for (int k = 0; k < 8; ++k) {
      const float db = cb - b[k], dg = cg - g[k], dr = cr - r[k];
      d[k] = db * db + dg * dg + dr * dr;
    }
    float m = d[0];
    for (int k = 1; k < 8; ++k) m = std::min(m, d[k]);
    return m;
#endif
  }
};

cv::Rect SearchRegion(const cv::Rect& window, double margin_factor, int min_margin,
                      const cv::Size& size) {
  const int m = std::max(min_margin, static_cast<int>(std::lround(
                                         margin_factor * std::max(window.width, window.height))));
  return cv::Rect(window.x - m, window.y - m, window.width + 2 * m, window.height + 2 * m) &
         cv::Rect(0, 0, size.width, size.height);
}

// ---- The row-mask fill (step 4) --------------------------------------------
// A fill's pixel test depends on the pixel's colour alone, so each row of S
// is tested at once (16 pixels a step where the CPU has AVX2) into a bit
// mask, and the region grows span by span on the masks: a span is the run of
// joinable, not yet joined bits around a pixel; the rows above and below are
// scanned along it for new runs by bit arithmetic. The same spans in the
// same order as a pixel-by-pixel span fill, so the same region, count and
// box (tested against it: WindowFitOptions::row_mask_fill).

// The number of 64-bit words a mask row of `width` bits takes.
inline int MaskWords(int width) { return (width + 63) >> 6; }

// The colour tests of one pixel (scalar).
inline bool NearPixel(const uint8_t* p, const Bgr& ref, int tol2) {
  return Distance2(Bgr{p[0], p[1], p[2]}, ref) <= tol2;
}
inline bool UnlikePixel(const uint8_t* p, const std::array<Bgr, 8>& colours, int foreground2) {
  const Bgr c{p[0], p[1], p[2]};
  for (const Bgr& k : colours)
    if (Distance2(c, k) <= foreground2) return false;
  return true;
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// 16 BGR pixels (48 bytes at p) as three planes of 16-bit lanes.
RAVEN_TARGET_AVX2 inline void LoadBgr16(const uint8_t* p, __m256i& b, __m256i& g, __m256i& r) {
  const BgrBlock16 block = LoadBgrBlock16(p);
  b = _mm256_cvtepu8_epi16(BgrPlane8(block, 0));
  g = _mm256_cvtepu8_epi16(BgrPlane8(block, 1));
  r = _mm256_cvtepu8_epi16(BgrPlane8(block, 2));
}

// Squared distances (eq. 3-1 before the root) of 16 pixels to one colour,
// saturated at 65535: exact against any threshold below it.
RAVEN_TARGET_AVX2 inline __m256i Distance2x16(__m256i b, __m256i g, __m256i r, const Bgr& c) {
  const __m256i db = _mm256_sub_epi16(b, _mm256_set1_epi16(static_cast<int16_t>(c.b)));
  const __m256i dg = _mm256_sub_epi16(g, _mm256_set1_epi16(static_cast<int16_t>(c.g)));
  const __m256i dr = _mm256_sub_epi16(r, _mm256_set1_epi16(static_cast<int16_t>(c.r)));
  return _mm256_adds_epu16(_mm256_adds_epu16(_mm256_mullo_epi16(db, db), _mm256_mullo_epi16(dg, dg)),
                           _mm256_mullo_epi16(dr, dr));
}

// 16 lanes of 0 / 0xffff as 16 bits.
RAVEN_TARGET_AVX2 inline uint64_t LaneBits16(__m256i m) {
  return static_cast<uint16_t>(_mm_movemask_epi8(
      _mm_packs_epi16(_mm256_castsi256_si128(m), _mm256_extracti128_si256(m, 1))));
}

RAVEN_TARGET_AVX2 void NearRowMaskAvx2(const uint8_t* row, int width, const uint8_t* end, const Bgr& ref,
                                       int tol2, uint64_t* out) {
  const __m256i t = _mm256_set1_epi16(static_cast<int16_t>(tol2));
  int x = 0;
  for (; x + 16 <= width || (x < width && row + 3 * x + 48 <= end); x += 16) {
    __m256i b, g, r;
    LoadBgr16(row + 3 * x, b, g, r);
    const __m256i d2 = Distance2x16(b, g, r, ref);
    out[x >> 6] |= LaneBits16(_mm256_cmpeq_epi16(_mm256_min_epu16(d2, t), d2)) << (x & 63);
  }
  for (; x < width; ++x)
    if (NearPixel(row + 3 * x, ref, tol2)) out[x >> 6] |= uint64_t{1} << (x & 63);
}

RAVEN_TARGET_AVX2 void UnlikeRowMaskAvx2(const uint8_t* row, int width, const uint8_t* end,
                                         const std::array<Bgr, 8>& colours, int foreground2,
                                         uint64_t* out) {
  const __m256i f = _mm256_set1_epi16(static_cast<int16_t>(foreground2));
  int x = 0;
  for (; x + 16 <= width || (x < width && row + 3 * x + 48 <= end); x += 16) {
    __m256i b, g, r;
    LoadBgr16(row + 3 * x, b, g, r);
    __m256i like = _mm256_setzero_si256();  // within foreground2 of some colour
    for (const Bgr& c : colours) {
      const __m256i d2 = Distance2x16(b, g, r, c);
      like = _mm256_or_si256(like, _mm256_cmpeq_epi16(_mm256_min_epu16(d2, f), d2));
    }
    out[x >> 6] |= (~LaneBits16(like) & 0xffffu) << (x & 63);
  }
  for (; x < width; ++x)
    if (UnlikePixel(row + 3 * x, colours, foreground2)) out[x >> 6] |= uint64_t{1} << (x & 63);
}
#endif

// Bit x of `out` (MaskWords(width) words, overwritten; bits past `width`
// clear): pixel x of `row` is within tol2 of ref. `end`: how far past the
// row the image may be read (whole 16-pixel steps, their extra bits cut).
// One mask row (both tests): the AVX2 kernel when the CPU has it and the
// threshold is below the 16-bit saturation, else the scalar test per pixel.
template <typename Avx2Kernel, typename PixelTest>
void RowMask(const uint8_t* row, int width, int threshold2, uint64_t* out, Avx2Kernel&& avx2, PixelTest&& test) {
  std::fill(out, out + MaskWords(width), uint64_t{0});
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (threshold2 < 65535 && CpuHasAvx2Fma()) {
    avx2();
    if (width & 63) out[width >> 6] &= (uint64_t{1} << (width & 63)) - 1;
    return;
  }
#else
  (void)threshold2;
  (void)avx2;
#endif
  for (int x = 0; x < width; ++x)
    if (test(row + 3 * x)) out[x >> 6] |= uint64_t{1} << (x & 63);
}

void NearRowMask(const uint8_t* row, int width, const uint8_t* end, const Bgr& ref, int tol2,
                 uint64_t* out) {
  RowMask(
      row, width, tol2, out,
      [&] {
#ifdef RAVEN_HAVE_AVX2_TARGET
        NearRowMaskAvx2(row, width, end, ref, tol2, out);
#else
        (void)end;
#endif
      },
      [&](const uint8_t* p) { return NearPixel(p, ref, tol2); });
}

// The same for the hybrid fill's second test: farther than foreground2
// from every one of `colours`.
void UnlikeRowMask(const uint8_t* row, int width, const uint8_t* end, const std::array<Bgr, 8>& colours,
                   int foreground2, uint64_t* out) {
  RowMask(
      row, width, foreground2, out,
      [&] {
#ifdef RAVEN_HAVE_AVX2_TARGET
        UnlikeRowMaskAvx2(row, width, end, colours, foreground2, out);
#else
        (void)end;
#endif
      },
      [&](const uint8_t* p) { return UnlikePixel(p, colours, foreground2); });
}

// Bits a..b of a row, one word at a time: fn(word, bits).
template <typename Fn>
inline void ForWordsOf(int a, int b, Fn&& fn) {
  for (int w = a >> 6; w <= b >> 6; ++w) {
    uint64_t bits = ~uint64_t{0};
    if (w == a >> 6) bits &= ~uint64_t{0} << (a & 63);
    if (w == b >> 6) bits &= (uint64_t{2} << (b & 63)) - 1;
    fn(w, bits);
  }
}

// A colour region in S-local coordinates.
struct Region {
  int count = 0;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // bounding box, S-local, inclusive
  bool touches = false;  // reached a border of S that is not the image's
  cv::Rect Box(const cv::Rect& search) const {
    return cv::Rect(x0 + search.x, y0 + search.y, x1 - x0 + 1, y1 - y0 + 1);
  }
};

// S's borders that are not the image's (S-local; -1: an image border):
// reaching one means the region may go on beyond S.
struct StopBorders {
  int x0, y0, x1, y1;
  StopBorders(const cv::Rect& s, const cv::Size& image)
      : x0(s.x > 0 ? 0 : -1), y0(s.y > 0 ? 0 : -1), x1(s.x + s.width < image.width ? s.width - 1 : -1),
        y1(s.y + s.height < image.height ? s.height - 1 : -1) {}
  bool Reached(int xl, int xr, int y) const { return xl == x0 || xr == x1 || y == y0 || y == y1; }
};

// Each row's first and last filled column (step 5b's row-span hull): reset
// for a search region of `rows` rows, widened by each filled span.
void ResetSpans(WindowFitWorkspace& ws, int rows) {
  ws.span_first.assign(static_cast<size_t>(rows), std::numeric_limits<int>::max());
  ws.span_last.assign(static_cast<size_t>(rows), -1);
}
inline void RecordSpan(WindowFitWorkspace& ws, int y, int xl, int xr) {
  ws.span_first[y] = std::min(ws.span_first[y], xl);
  ws.span_last[y] = std::max(ws.span_last[y], xr);
}
// The pixels of the region's row-span hull: per row, from its first to its
// last pixel (a ring's or a figure's holes filled, the gaps between a
// leak's branches not).
int SpanHull(const WindowFitWorkspace& ws, const Region& region) {
  int hull = 0;
  for (int y = region.y0; y <= region.y1; ++y)
    if (ws.span_last[y] >= ws.span_first[y]) hull += ws.span_last[y] - ws.span_first[y] + 1;
  return hull;
}

// The plain fill and its hybrid extension in one search region, on row
// masks computed a 64-pixel word at a time when the fill first reads the
// word (a fill in a wide S, hd, reads a few words of the rows it reaches).
class RowMaskFill {
 public:
  RowMaskFill(const cv::Mat& image, const cv::Rect& s, const Bgr& ref, int tol2,
              const std::array<Bgr, 8>& background, int foreground2, WindowFitWorkspace& ws)
      : image_(image), s_(s), ref_(ref), tol2_(tol2), background_(background), foreground2_(foreground2),
        ws_(ws), words_(MaskWords(s.width)), stops_(s, image.size()) {
    const size_t cells = static_cast<size_t>(words_) * s.height;
    if (ws.near_mask.size() < cells) {
      ws.near_mask.resize(cells);
      ws.hybrid_mask.resize(cells);
      ws.joined.resize(cells);
      ws.word_state.resize(cells);
    }
    std::fill(ws.word_state.begin(), ws.word_state.begin() + static_cast<std::ptrdiff_t>(cells), uint8_t{0});
    std::fill(ws.joined.begin(), ws.joined.begin() + static_cast<std::ptrdiff_t>(cells), uint64_t{0});
    // At most two pushes per pixel (from the spans above and below it) and
    // one per pixel of the hybrid extension's start: fewer than 3 (area + 1).
    const size_t stack_size = 3 * static_cast<size_t>(s.area()) + 3;
    if (ws.stack.size() < stack_size) ws.stack.resize(stack_size);
  }

  // The plain fill from the S-local seed (which joins whatever its colour).
  Region Plain(int seed_x, int seed_y) {
    seed_x_ = seed_x;
    seed_y_ = seed_y;
    Region start;
    start.x0 = start.x1 = seed_x;
    start.y0 = start.y1 = seed_y;
    top_ = 0;
    Push(seed_x, seed_y);
    return Flood</*kHybrid=*/false>(start);
  }

  // The hybrid region (pixels unlike every background colour join too),
  // grown from `plain` (Plain's result, its pixels still marked joined):
  // from the pixels beside it that the hybrid test takes.
  Region Hybrid(const Region& plain) {
    top_ = 0;
    const int y_first = std::max(0, plain.y0 - 1), y_last = std::min(s_.height - 1, plain.y1 + 1);
    // The region's 4-neighbours lie within its box grown by one.
    const int w_first = std::max(0, plain.x0 - 1) >> 6, w_last = std::min(s_.width - 1, plain.x1 + 1) >> 6;
    for (int y = y_first; y <= y_last; ++y) {
      const uint64_t* here = Joined(y);
      const uint64_t* above = y > plain.y0 ? Joined(y - 1) : nullptr;
      const uint64_t* below = y < plain.y1 ? Joined(y + 1) : nullptr;
      uint64_t carry = 0;
      for (int w = w_first; w <= w_last; ++w) {
        uint64_t rim = here[w] << 1 | (w > 0 ? here[w - 1] >> 63 : 0) | here[w] >> 1 |
                       (w + 1 < words_ ? here[w + 1] << 63 : 0);
        if (above) rim |= above[w];
        if (below) rim |= below[w];
        rim &= ~here[w];
        const uint64_t c = rim ? rim & MaskWord<true>(y, w) : 0;
        uint64_t starts = c & ~(c << 1 | carry);
        carry = c >> 63;
        for (; starts; starts &= starts - 1) Push((w << 6) + std::countr_zero(starts), y);
      }
    }
    return Flood</*kHybrid=*/true>(plain);
  }

 private:
  uint64_t* Joined(int y) { return ws_.joined.data() + static_cast<size_t>(y) * words_; }

  // Word w of row y of the plain test's mask (kHybrid false) or the hybrid
  // test's, computed on first use.
  template <bool kHybrid>
  uint64_t MaskWord(int y, int w) {
    const size_t at = static_cast<size_t>(y) * words_ + w;
    uint8_t& state = ws_.word_state[at];
    if (!(state & kNearDone)) {
      const int x0 = w << 6;
      NearRowMask(Pixels(y) + 3 * x0, std::min(64, s_.width - x0), image_.dataend, ref_, tol2_,
                  &ws_.near_mask[at]);
      if (y == seed_y_ && w == seed_x_ >> 6) ws_.near_mask[at] |= uint64_t{1} << (seed_x_ & 63);
      state |= kNearDone;
    }
    if constexpr (!kHybrid) {
      return ws_.near_mask[at];
    } else {
      if (!(state & kHybridDone)) {
        const int x0 = w << 6;
        UnlikeRowMask(Pixels(y) + 3 * x0, std::min(64, s_.width - x0), image_.dataend, background_,
                      foreground2_, &ws_.hybrid_mask[at]);
        ws_.hybrid_mask[at] |= ws_.near_mask[at];
        state |= kHybridDone;
      }
      return ws_.hybrid_mask[at];
    }
  }
  const uint8_t* Pixels(int y) const { return image_.ptr<uint8_t>(s_.y + y) + 3 * s_.x; }

  // The run of joinable, not yet joined pixels of row y around x (which is
  // one): its first and last column.
  template <bool kHybrid>
  int RunStart(int y, int x) {
    const uint64_t* joined = Joined(y);
    int w = x >> 6;
    uint64_t gaps = ~(MaskWord<kHybrid>(y, w) & ~joined[w]) & ((uint64_t{2} << (x & 63)) - 1);  // bits <= x
    while (gaps == 0) {
      if (--w < 0) return 0;
      gaps = ~(MaskWord<kHybrid>(y, w) & ~joined[w]);
    }
    return (w << 6) + 64 - std::countl_zero(gaps);
  }
  template <bool kHybrid>
  int RunEnd(int y, int x) {
    const uint64_t* joined = Joined(y);
    int w = x >> 6;
    uint64_t gaps = ~(MaskWord<kHybrid>(y, w) & ~joined[w]) & (~uint64_t{0} << (x & 63));  // bits >= x
    while (gaps == 0) {
      if (++w == words_) return (words_ << 6) - 1;
      gaps = ~(MaskWord<kHybrid>(y, w) & ~joined[w]);
    }
    return (w << 6) + std::countr_zero(gaps) - 1;
  }

  void Push(int x, int y) { ws_.stack[top_++] = static_cast<uint32_t>(y) << 16 | static_cast<uint32_t>(x); }

  template <bool kHybrid>
  Region Flood(Region region) {
    while (top_ > 0) {
      const uint32_t packed = ws_.stack[--top_];
      const int x = static_cast<int>(packed & 0xffffu), y = static_cast<int>(packed >> 16);
      uint64_t* const joined = Joined(y);
      if (joined[x >> 6] >> (x & 63) & 1) continue;  // filled by another span meanwhile
      const int xl = RunStart<kHybrid>(y, x), xr = RunEnd<kHybrid>(y, x);
      ForWordsOf(xl, xr, [&](int w, uint64_t bits) { joined[w] |= bits; });
      RecordSpan(ws_, y, xl, xr);
      region.count += xr - xl + 1;
      if (stops_.Reached(xl, xr, y)) {
        region.touches = true;
        break;
      }
      region.x0 = std::min(region.x0, xl);
      region.x1 = std::max(region.x1, xr);
      region.y0 = std::min(region.y0, y);
      region.y1 = std::max(region.y1, y);
      for (const int ny : {y - 1, y + 1}) {
        if (ny < 0 || ny >= s_.height) continue;
        const uint64_t* const j = Joined(ny);
        uint64_t carry = 0;
        ForWordsOf(xl, xr, [&](int w, uint64_t bits) {
          const uint64_t c = MaskWord<kHybrid>(ny, w) & ~j[w] & bits;
          uint64_t starts = c & ~(c << 1 | carry);
          carry = c >> 63;
          for (; starts; starts &= starts - 1) Push((w << 6) + std::countr_zero(starts), ny);
        });
      }
    }
    return region;
  }

  static constexpr uint8_t kNearDone = 1, kHybridDone = 2;
  const cv::Mat& image_;
  const cv::Rect s_;
  const Bgr ref_;
  const int tol2_;
  const std::array<Bgr, 8>& background_;
  const int foreground2_;
  WindowFitWorkspace& ws_;
  const int words_;
  const StopBorders stops_;
  int seed_x_ = 0, seed_y_ = 0;
  int top_ = 0;
};

}  // namespace

std::string WindowFitOptions::Check() const {
  if (!(std::isfinite(margin_factor) && margin_factor >= 0 && margin_factor <= 16))
    return "margin_factor: must be in [0, 16]";
  if (min_margin_px < 1 || min_margin_px > 1024) return "min_margin_px: must be in [1, 1024]";
  if (!(std::isfinite(growth_factor) && growth_factor >= 1 && growth_factor <= 16))
    return "growth_factor: must be in [1, 16]";
  if (max_growths < 0 || max_growths > 8) return "max_growths: must be in [0, 8]";
  if (!(std::isfinite(tolerance) && tolerance > 0 && tolerance <= 450))
    return "tolerance: must be in (0, 450]";
  if (!(std::isfinite(min_seed_contrast) && min_seed_contrast >= 0 && min_seed_contrast <= 450))
    return "min_seed_contrast: must be in [0, 450]";
  if (!(std::isfinite(foreground_contrast) && foreground_contrast > 0 && foreground_contrast <= 450))
    return "foreground_contrast: must be in (0, 450]";
  if (!(std::isfinite(max_hybrid_extension) && max_hybrid_extension <= 16))
    return "max_hybrid_extension: must be finite and <= 16 (< 0: no bound)";
  if (!(std::isfinite(faint_tolerance_ratio) && faint_tolerance_ratio >= 0 && faint_tolerance_ratio < 1))
    return "faint_tolerance_ratio: must be in [0, 1)";
  if (faint_reach_px < 0) return "faint_reach_px: must be >= 0";
  if (faint_min_side_px < 1) return "faint_min_side_px: must be >= 1";
  if (min_region_px < 1) return "min_region_px: must be >= 1";
  if (!(std::isfinite(min_fill_ratio) && min_fill_ratio >= 0 && min_fill_ratio <= 1))
    return "min_fill_ratio: must be in [0, 1]";
  if (min_fill_box_px < 1) return "min_fill_box_px: must be >= 1";
  if (second_fit_min_px < 0) return "second_fit_min_px: must be >= 0";
  if (edge_band_px < 1) return "edge_band_px: must be >= 1";
  if (!(std::isfinite(min_edge_density) && min_edge_density >= 0))
    return "min_edge_density: must be finite and >= 0";
  if (!(std::isfinite(min_each_edge_density) && min_each_edge_density >= 0))
    return "min_each_edge_density: must be finite and >= 0";
  return {};
}

const char* WindowFitStatusName(WindowFitStatus status) {
  switch (status) {
    case WindowFitStatus::kFitted: return "fitted";
    case WindowFitStatus::kLowContrast: return "low-contrast";
    case WindowFitStatus::kTooSmall: return "too-small";
    case WindowFitStatus::kUnbounded: return "unbounded";
    case WindowFitStatus::kNoEdgeSupport: return "no-edge-support";
  }
  return "unknown";
}

namespace {

void CheckFitInputs(const cv::Mat& image, const cv::Rect& window, const char* what) {
  if (image.empty() || image.type() != CV_8UC3)
    throw std::invalid_argument(std::string(what) + ": image must be non-empty CV_8UC3");
  if (image.cols > 65535 || image.rows > 65535)  // the fill packs (x, y) in 16 bits each
    throw std::invalid_argument(std::string(what) + ": image wider or taller than 65535 px");
  if (window.width <= 0 || window.height <= 0 ||
      (window & cv::Rect(0, 0, image.cols, image.rows)) != window)
    throw std::invalid_argument(std::string(what) + ": window must be non-empty and inside the image");
}

// A colour region fitted at one tolerance (steps 4-6) in one search region.
struct RegionFit {
  WindowFitStatus status = WindowFitStatus::kTooSmall;  // kUnbounded: it reached S's border
  cv::Rect rect;                                         // kFitted: the region's box
  int region_px = 0;
  cv::Vec3b reference{0, 0, 0};
  bool face_alternative = false;
  cv::Rect face_rect;
};

// Steps 2-6 (window_fit.h). unlike: seeds within the tolerance of this
// colour are not taken (a second fit); max_growths: step 5's growths of S.
WindowFit Fit(const cv::Mat& image, const cv::Rect& window, const WindowFitOptions& o,
              WindowFitWorkspace& ws, const FeatureIntegral* features, const Bgr* unlike,
              int max_growths) {
  WindowFit fit;
  fit.rect = window;
  double margin_factor = o.margin_factor;
  int min_margin = o.min_margin_px;
  const int tolerance2 = static_cast<int>(std::floor(o.tolerance * o.tolerance));
  // Step 5's growth: S's margin times growth_factor.
  const auto grow_search_region = [&] {
    margin_factor *= o.growth_factor;
    min_margin = static_cast<int>(std::ceil(min_margin * o.growth_factor));
  };
  // The window stays as the zoom made it, for this reason.
  const auto unfitted = [&](WindowFitStatus status) {
    fit.status = status;
    fit.rect = window;
    return fit;
  };
  for (int growth = 0;; ++growth) {
    const cv::Rect s = SearchRegion(window, margin_factor, min_margin, image.size());
    // 2-3. Background colours and the seed.
    std::array<Bgr, 8> ring;
    const int ring_n = RingColours(image, s, ring);
    const BackgroundColours background(ring, ring_n);
    std::array<Bgr, 8> background_colours;  // the ring's colours, the missing ones repeating the first
    for (int k = 0; k < 8; ++k) background_colours[k] = ring[k < ring_n ? k : 0];
    int best2 = -1;
    cv::Point seed = window.tl();
    // At most ~8x8 candidates: a large window (HD) is sampled on a grid,
    // its conspicuous colour covers many samples.
    const int stride = std::max(1, std::max(window.width, window.height) / 8);
    for (int y = window.y; y < window.y + window.height; y += stride) {
      for (int x = window.x; x < window.x + window.width; x += stride) {
        if (unlike && Distance2(At(image, x, y), *unlike) <= tolerance2) continue;
        const int nearest2 = static_cast<int>(background.Nearest2(image.ptr<uint8_t>(y) + 3 * x));
        if (nearest2 > best2) {
          best2 = nearest2;
          seed = {x, y};
        }
      }
    }
    fit.seed_contrast = std::sqrt(static_cast<double>(std::max(0, best2)));
    if (fit.seed_contrast < o.min_seed_contrast) {
      // Either nothing stands out, or S's border lies on the object itself
      // (a piece of a large target): a larger S tells which.
      if (o.grow_on_low_contrast && growth < max_growths) {
        grow_search_region();
        continue;
      }
      return unfitted(WindowFitStatus::kLowContrast);
    }
    // Steps 4-6 with the fill tolerance tol2 (squared), in the search
    // region s (this S, or a part of it holding the seed's 3x3 neighbours).
    // bounded: a hybrid region reaching s's border fails too (kUnbounded)
    // instead of leaving the plain one.
    const auto fit_region = [&](const int tol2, const cv::Rect& s, const bool bounded) {
      RegionFit out;
      // The reference colour: the mean of the seed's 3x3 neighbours (inside S)
      // within tolerance of the seed - less noisy than the seed alone, and not
      // pulled towards the background at a small object's rim.
      Bgr ref;
      {
        const Bgr sc = At(image, seed.x, seed.y);
        int n = 0, b = 0, g = 0, r = 0;
        for (int y = std::max(s.y, seed.y - 1); y <= std::min(s.y + s.height - 1, seed.y + 1); ++y)
          for (int x = std::max(s.x, seed.x - 1); x <= std::min(s.x + s.width - 1, seed.x + 1); ++x) {
            const Bgr c = At(image, x, y);
            if (Distance2(c, sc) > tol2) continue;
            b += c.b;
            g += c.g;
            r += c.r;
            ++n;
          }
        ref = {b / n, g / n, r / n};  // n >= 1: the seed itself
      }
      out.reference = cv::Vec3b(static_cast<uint8_t>(ref.b), static_cast<uint8_t>(ref.g),
                                static_cast<uint8_t>(ref.r));
      // 4. Fixed-range fill from the seed (the seed itself always joins, even
      // when the reference differs from it by more than the tolerance): the
      // 4-connected region, filled span by span. Whether a pixel joins
      // depends on its colour alone: the row-mask fill (RowMaskFill) tests
      // whole rows of S at once; the reference fill below tests pixel by
      // pixel and stamps each answer.
      const int foreground2 = static_cast<int>(std::floor(o.foreground_contrast * o.foreground_contrast));
      std::optional<RowMaskFill> rows;
      if (o.row_mask_fill) rows.emplace(image, s, ref, tol2, background_colours, foreground2, ws);
      const int sw = s.width, sh = s.height;
      const int pw = sw + 2;  // the stamp grid's row: S plus the frame
      if (!rows) {  // the reference fill's stamps (the row-mask fill sized its own buffers)
        const size_t padded = static_cast<size_t>(pw) * (sh + 2);
        if (ws.stamp.size() < padded) ws.stamp.resize(padded, 0);
        // At most one push per run of joinable pixels in the rows above and
        // below each filled span, and one per extension seed (below): fewer
        // than 3 (area + 1).
        const size_t stack_size = 3 * static_cast<size_t>(s.area()) + 3;
        if (ws.stack.size() < stack_size) ws.stack.resize(stack_size);
        if (ws.rejected.size() < static_cast<size_t>(s.area())) ws.rejected.resize(s.area());
        if (ws.next_stamp > UINT32_MAX - 6) {  // after ~7e8 fits: start again
          std::fill(ws.stamp.begin(), ws.stamp.end(), 0);
          ws.next_stamp = 1;
        }
      }
      uint32_t* const stamp = ws.stamp.data();
      uint32_t* const stack = ws.stack.data();
      const uint8_t* const origin = image.ptr<uint8_t>(s.y) + 3 * s.x;
      const size_t step = image.step[0];
      // S's borders that are not the image's: reaching one means the region
      // may go on beyond S (an image border bounds the object as well as S
      // would). The fill stops there: the answer is a larger S or none.
      const int stop_x0 = s.x > 0 ? 0 : -1, stop_y0 = s.y > 0 ? 0 : -1;
      const int stop_x1 = s.x + sw < image.cols ? sw - 1 : -1;
      const int stop_y1 = s.y + sh < image.rows ? sh - 1 : -1;
      // The plain fill's stamps, which the hybrid extension reads.
      const uint32_t plain_joined = ws.next_stamp, plain_rejected = ws.next_stamp + 2;
      int rejected_count = 0;  // the plain fill's rejected pixels, in ws.rejected
      // One span fill. kHybrid false: the plain fill from the seed. kHybrid
      // true: the hybrid region, grown from the plain one (which it contains:
      // its test is the plain test or another). Every pixel 4-adjacent to the
      // plain region was tested by the plain fill (each span's ends and the
      // rows above and below it), so the hybrid region is the plain region
      // plus what its rejected pixels that join the hybrid fill reach: the
      // plain region is not filled again.
      const auto fill = [&]<bool kHybrid>(const Region& start) {
        // A pixel is joined (in the region), joinable (tested, joins, waiting
        // on the stack) or rejected (tested, does not join: never tested again).
        const uint32_t joined = ws.next_stamp, joinable = ws.next_stamp + 1,
                       rejected = ws.next_stamp + 2;
        ws.next_stamp += 3;
        for (int x = 0; x < pw; ++x) stamp[x] = stamp[(sh + 1) * pw + x] = rejected;
        for (int y = 1; y <= sh; ++y) stamp[y * pw] = stamp[y * pw + sw + 1] = rejected;
        int top = 0;
        const auto joins = [&](const uint8_t* p, bool plain_tested) {
          if (!plain_tested) {
            const Bgr c{p[0], p[1], p[2]};
            if (Distance2(c, ref) <= tol2) return true;
          }
          if constexpr (!kHybrid) return false;
          // Hybrid fill: anything unlike every background colour joins too
          // (a sign's figure inside its face).
          return background.Nearest2(p) > static_cast<float>(foreground2);
        };
        // Whether S-local (lx, ly) joins, from its stamp or by testing it (and
        // stamping the answer). The frame is stamped, so only pixels inside S
        // are read.
        const auto can_join = [&](int lx, int ly) {
          uint32_t& st = stamp[(ly + 1) * pw + lx + 1];
          // One test for "stamped by this fill": joined, joinable and rejected
          // are consecutive.
          if (const uint32_t state = st - joined; state < 3) return state == 1;
          bool plain_tested = false;
          if constexpr (kHybrid) {
            if (st == plain_joined) return false;  // in the region already
            plain_tested = st == plain_rejected;   // failed the plain test
          }
          const bool j = joins(origin + ly * step + 3 * lx, plain_tested);
          st = j ? joinable : rejected;
          if constexpr (!kHybrid)
            if (!j) ws.rejected[rejected_count++] = static_cast<uint32_t>(ly) << 16 | static_cast<uint32_t>(lx);
          return j;
        };
        Region region = start;
        if constexpr (kHybrid) {
          for (int k = 0; k < rejected_count; ++k) {
            const uint32_t packed = ws.rejected[k];
            if (can_join(static_cast<int>(packed & 0xffffu), static_cast<int>(packed >> 16)))
              stack[top++] = packed;
          }
        } else {
          const int lx = seed.x - s.x, ly = seed.y - s.y;
          stamp[(ly + 1) * pw + lx + 1] = joinable;
          stack[top++] = static_cast<uint32_t>(ly) << 16 | static_cast<uint32_t>(lx);
        }
        // Span fill: a popped pixel's run along its row joins as one span, and
        // the rows above and below are scanned along the span for new runs.
        while (top > 0) {
          const uint32_t packed = stack[--top];
          const int x = static_cast<int>(packed & 0xffffu), y = static_cast<int>(packed >> 16);
          uint32_t* const row = stamp + (y + 1) * pw + 1;
          if (row[x] == joined) continue;  // filled by another span meanwhile
          int xl = x, xr = x;
          while (can_join(xl - 1, y)) --xl;
          while (can_join(xr + 1, y)) ++xr;
          for (int i = xl; i <= xr; ++i) row[i] = joined;
          RecordSpan(ws, y, xl, xr);
          region.count += xr - xl + 1;
          if (xl == stop_x0 || xr == stop_x1 || y == stop_y0 || y == stop_y1) {
            region.touches = true;
            break;
          }
          region.x0 = std::min(region.x0, xl);
          region.x1 = std::max(region.x1, xr);
          region.y0 = std::min(region.y0, y);
          region.y1 = std::max(region.y1, y);
          for (const int ny : {y - 1, y + 1}) {
            bool in_run = false;
            for (int i = xl; i <= xr; ++i) {
              const bool j = can_join(i, ny);
              if (j && !in_run) stack[top++] = static_cast<uint32_t>(ny) << 16 | static_cast<uint32_t>(i);
              in_run = j;
            }
          }
        }
        return region;
      };
      // 6. The zoom's acceptance test on a fitted box (3.5), given the features.
      const auto edge_supported = [&](const cv::Rect& box) {
        if (!features) return true;
        const EdgeDensities e = ComputeEdgeDensities(*features, box, o.edge_band_px,
                                                     /*find_detached=*/false);
        bool ok = e.collective >= o.min_edge_density;
        for (int k = 0; k < 4; ++k) ok = ok && e.density[k] >= o.min_each_edge_density;
        return ok;
      };
      // 5b. A hybrid region filling less of its box's than min_fill_ratio
      // (by its row-span hull; a box at least min_fill_box_px large) is not
      // a face with its figure but the foreground test leaking along the
      // clutter.
      const auto compact = [&](const Region& region, int hull) {
        const int area = (region.x1 - region.x0 + 1) * (region.y1 - region.y0 + 1);
        return area < o.min_fill_box_px || hull >= o.min_fill_ratio * area;
      };
      // 4-6: the hybrid fill's region when it passes 5 and 6 (join_foreground),
      // else the plain fill's. The plain fill runs first: the hybrid region
      // contains the plain one (its test is the plain test or another), so when
      // the plain fill reaches S's border the hybrid one does too, and is not
      // run - the same answer as hybrid first, for less work.
      Region at_seed;  // the plain fill starts from the seed's box, no pixel counted
      at_seed.x0 = at_seed.x1 = seed.x - s.x;
      at_seed.y0 = at_seed.y1 = seed.y - s.y;
      ResetSpans(ws, sh);
      const Region plain =
          rows ? rows->Plain(seed.x - s.x, seed.y - s.y) : fill.template operator()<false>(at_seed);
      out.region_px = plain.count;
      if (plain.touches) {
        out.status = WindowFitStatus::kUnbounded;
        return out;
      }
      if (o.join_foreground) {
        const Region hybrid = rows ? rows->Hybrid(plain) : fill.template operator()<true>(plain);
        const int hybrid_hull = hybrid.touches ? 0 : SpanHull(ws, hybrid);
        // How far the hybrid box reaches past the plain one, against the bound.
        const auto beyond_extension = [&] {
          if (o.max_hybrid_extension < 0) return false;
          const int w = plain.x1 - plain.x0 + 1, h = plain.y1 - plain.y0 + 1;
          const int lx = std::max(1, static_cast<int>(o.max_hybrid_extension * w));
          const int ly = std::max(1, static_cast<int>(o.max_hybrid_extension * h));
          return plain.x0 - hybrid.x0 > lx || hybrid.x1 - plain.x1 > lx || plain.y0 - hybrid.y0 > ly ||
                 hybrid.y1 - plain.y1 > ly;
        };
        if (bounded && hybrid.touches) {
          out.status = WindowFitStatus::kUnbounded;
          return out;
        }
        if (!hybrid.touches && hybrid.count >= o.min_region_px && compact(hybrid, hybrid_hull) &&
            edge_supported(hybrid.Box(s))) {
          if (beyond_extension() && plain.count >= o.min_region_px && edge_supported(plain.Box(s))) {
            out.face_alternative = true;
            out.face_rect = plain.Box(s);
          }
          out.region_px = hybrid.count;
          out.status = WindowFitStatus::kFitted;
          out.rect = hybrid.Box(s);
          return out;
        }
      }
      if (plain.count < o.min_region_px) {
        out.status = WindowFitStatus::kTooSmall;
      } else if (!edge_supported(plain.Box(s))) {
        out.status = WindowFitStatus::kNoEdgeSupport;
      } else {
        out.status = WindowFitStatus::kFitted;
        out.rect = plain.Box(s);
      }
      return out;
    };

    // The faint fit, once, in the first S: a fill's tolerance must stay
    // below the contrast the object has against its surroundings, or the
    // region leaks into them (or stops at an arbitrary gradient); a seed
    // this faint is filled again with faint_tolerance_ratio x its contrast.
    if (growth == 0 && o.faint_tolerance_ratio > 0 &&
        o.faint_tolerance_ratio * fit.seed_contrast < o.tolerance) {
      const double t = o.faint_tolerance_ratio * fit.seed_contrast;
      const int m = o.faint_reach_px;
      const cv::Rect reach(window.x - m, window.y - m, window.width + 2 * m, window.height + 2 * m);
      // Filled only one pixel past the reach: a region (plain or hybrid)
      // getting there would not be kept, and S is several times larger.
      const cv::Rect near(reach.x - 1, reach.y - 1, reach.width + 2, reach.height + 2);
      const RegionFit faint = fit_region(static_cast<int>(std::floor(t * t)), near & s, /*bounded=*/true);
      const auto kept = [&](const cv::Rect& r) {
        return (r & reach) == r && r.width >= o.faint_min_side_px && r.height >= o.faint_min_side_px;
      };
      if (faint.status == WindowFitStatus::kFitted && kept(faint.rect)) {
        fit.faint_alternative = true;
        fit.faint_rect = faint.rect;
        if (faint.face_alternative && kept(faint.face_rect)) {
          fit.faint_face_alternative = true;
          fit.faint_face_rect = faint.face_rect;
        }
      }
    }
    const RegionFit r = fit_region(tolerance2, s, /*bounded=*/false);
    fit.region_px = r.region_px;
    fit.reference = r.reference;
    if (r.status == WindowFitStatus::kUnbounded && growth < max_growths) {
      grow_search_region();
      continue;
    }
    if (r.status != WindowFitStatus::kFitted) return unfitted(r.status);
    fit.status = WindowFitStatus::kFitted;
    fit.rect = r.rect;
    fit.face_alternative = r.face_alternative;
    fit.face_rect = r.face_rect;
    return fit;
  }
}

}  // namespace

WindowFit FitWindowToColourRegion(const cv::Mat& image, const cv::Rect& window,
                                  const WindowFitOptions& options, WindowFitWorkspace& workspace,
                                  const FeatureIntegral* features) {
  CheckFitInputs(image, window, "FitWindowToColourRegion");
  return Fit(image, window, options, workspace, features, nullptr, options.max_growths);
}

WindowFit FitSecondColourRegion(const cv::Mat& image, const cv::Rect& window,
                                const cv::Vec3b& first_reference, const WindowFitOptions& options,
                                WindowFitWorkspace& workspace, const FeatureIntegral* features) {
  CheckFitInputs(image, window, "FitSecondColourRegion");
  const Bgr unlike{first_reference[0], first_reference[1], first_reference[2]};
  return Fit(image, window, options, workspace, features, &unlike, /*max_growths=*/0);
}

void FitWindowsToColourRegions(const cv::Mat& image, std::span<cv::Rect> windows,
                               const WindowFitOptions& options, std::vector<WindowFit>& fits,
                               WindowFitWorkspace& workspace, const FeatureIntegral* features) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("FitWindowsToColourRegions: " + e);
  fits.clear();
  for (cv::Rect& w : windows) {
    const WindowFit f = FitWindowToColourRegion(image, w, options, workspace, features);
    w = f.rect;
    fits.push_back(f);
  }
}

void FitSecondColourRegions(const cv::Mat& image, std::span<const cv::Rect> windows,
                             std::span<const WindowFit> fits, const WindowFitOptions& options,
                             std::vector<cv::Rect>& second_windows, std::vector<int>& second_of,
                             WindowFitWorkspace& workspace, const FeatureIntegral* features) {
  if (const std::string e = options.Check(); !e.empty())
    throw std::invalid_argument("FitSecondColourRegions: " + e);
  if (fits.size() != windows.size())
    throw std::invalid_argument("FitSecondColourRegions: one fit per window expected");
  second_windows.clear();
  second_of.clear();
  if (options.second_fit_min_px <= 0) return;
  for (size_t i = 0; i < windows.size(); ++i) {
    const cv::Rect& w = windows[i];
    if (fits[i].status != WindowFitStatus::kFitted || w.width < options.second_fit_min_px ||
        w.height < options.second_fit_min_px)
      continue;
    const WindowFit second = FitSecondColourRegion(image, w, fits[i].reference, options, workspace, features);
    if (second.status == WindowFitStatus::kFitted) {
      second_windows.push_back(second.rect);
      second_of.push_back(static_cast<int>(i));
    }
    AppendAlternativeBoxes(second, static_cast<int>(i), second_windows, second_of);
  }
}

void AppendAlternativeBoxes(const WindowFit& fit, int window_index, std::vector<cv::Rect>& rects,
                            std::vector<int>& of) {
  // A box repeating the fit's own (when fitted) or an earlier alternative
  // would be corresponded twice.
  const bool fitted = fit.status == WindowFitStatus::kFitted;
  std::array<cv::Rect, 3> taken;
  int n = 0;
  const auto add = [&](bool wanted, const cv::Rect& r) {
    if (!wanted || (fitted && r == fit.rect)) return;
    for (int k = 0; k < n; ++k)
      if (taken[k] == r) return;
    taken[n++] = r;
    rects.push_back(r);
    of.push_back(window_index);
  };
  add(fitted && fit.face_alternative, fit.face_rect);
  add(fit.faint_alternative, fit.faint_rect);
  add(fit.faint_alternative && fit.faint_face_alternative, fit.faint_face_rect);
}

}  // namespace raven
