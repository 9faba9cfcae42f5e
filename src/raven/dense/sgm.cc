#include "raven/dense/sgm.h"

#include <algorithm>
#include <bit>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <thread>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/dense/simd_util.h"

namespace raven::dense {
namespace {

inline uint8_t Sat8(int v) { return static_cast<uint8_t>(v > 255 ? 255 : v); }
inline int RoundUp16(int v) { return (v + 15) / 16 * 16; }

// Slot padding around each pixel's lanes in the path rows: the previous
// pixel's band is read at offset o = base(p) - base(p-r) and o - 1 .. o + 1;
// clamping o to +-(lanes + 1) changes nothing (every read is outside the band
// then, i.e. 255) and bounds the reads to lanes + 2 either side.
int SlotPad(const SgmProblem& problem) { return problem.band_base ? RoundUp16(problem.lanes + 2) : 16; }

inline int BandOffset(int o, int lanes) { return std::clamp(o, -(lanes + 1), lanes + 1); }

// The sweeps' column strips: at least 16 pixels wide; extra threads sit
// them out. Strip s covers columns [StripX0(s), StripX0(s + 1)).
int SweepStrips(int width, int threads) { return std::max(1, std::min(threads, width / 16)); }
int StripX0(int width, int strip, int strips) { return static_cast<int>(static_cast<long>(strip) * width / strips); }

void CheckBands(const SgmProblem& problem) {
  if (!problem.band_base) return;
  // Every frame, so vectorised (OpenCV's minMaxLoc); the exact pixel is
  // looked for only when something is out of range.
  const cv::Mat bands(problem.height, problem.width, CV_16SC1, const_cast<int16_t*>(problem.band_base));
  double lo = 0, hi = 0;
  cv::Point at_lo, at_hi;
  cv::minMaxLoc(bands, &lo, &hi, &at_lo, &at_hi);
  if (lo >= problem.min_disparity && hi <= problem.max_disparity) return;
  const cv::Point at = lo < problem.min_disparity ? at_lo : at_hi;
  throw std::invalid_argument("SgmProblem: band_base at pixel " + std::to_string(at.x) + "," + std::to_string(at.y) +
                              " is " + std::to_string(bands.at<int16_t>(at)) + ", outside the range [" +
                              std::to_string(problem.min_disparity) + ", " + std::to_string(problem.max_disparity) +
                              "]");
}

void CheckProblem(const SgmProblem& problem) {
  if (const std::string e = problem.Check(); !e.empty()) throw std::invalid_argument("SgmProblem: " + e);
  CheckBands(problem);
}

// The recurrence for one pixel on one path, all lanes: eq. 13 in saturating
// 8 bits. prev: lane 0 of the previous pixel's slot; o: band offset (already
// clamped); prev_min: min_k L(p-r, k) in all 16 bytes; p2: P2 in all 16
// bytes. Writes L(p, .) to out and its minimum, again in all 16 bytes, to
// out_min: keeping minima as whole vectors saves the byte broadcast that
// SSE2 needs four instructions for, at every step of every path.
#if RAVEN_DENSE_SIMD
// min over the 16 bytes, in every byte: a butterfly of halves, so that the
// answer needs no broadcast afterwards.
inline cv::v_uint8x16 AllLanesMin(cv::v_uint8x16 v) {
  v = cv::v_min(v, cv::v_reinterpret_as_u8(cv::v_reverse(cv::v_reinterpret_as_u64(v))));
  v = cv::v_min(v, cv::v_reinterpret_as_u8(cv::v_reverse(cv::v_reinterpret_as_u32(v))));
  const cv::v_uint32x4 d = cv::v_reinterpret_as_u32(v);
  v = cv::v_min(v, cv::v_reinterpret_as_u8(cv::v_shl<16>(d) | cv::v_shr<16>(d)));
  const cv::v_uint16x8 w = cv::v_reinterpret_as_u16(v);
  return cv::v_min(v, cv::v_reinterpret_as_u8(cv::v_shl<8>(w) | cv::v_shr<8>(w)));
}

inline void PathStep(const uint8_t* prev, int o, const uint8_t* prev_min, const cv::v_uint8x16& vp1,
                     const uint8_t* p2, const uint8_t* cost, uint8_t* out, uint8_t* out_min, int chunks) {
  const cv::v_uint8x16 vprev_min = cv::v_load(prev_min);
  const cv::v_uint8x16 vjump = vprev_min + cv::v_load(p2);  // saturating, as Sat8(prev_min + p2)
  cv::v_uint8x16 vmin = cv::v_setall_u8(255);
  const uint8_t* q = prev + o;
  for (int c = 0; c < chunks; ++c, q += 16, cost += 16, out += 16) {
    // '+' on v_uint8x16 saturates (paddusb), as the reference's Sat8.
    cv::v_uint8x16 t = cv::v_min(cv::v_load(q - 1) + vp1, cv::v_load(q + 1) + vp1);
    t = cv::v_min(cv::v_min(t, cv::v_load(q)), vjump);
    const cv::v_uint8x16 l = cv::v_load(cost) + (t - vprev_min);  // t >= prev_min: no wrap
    cv::v_store(out, l);
    vmin = cv::v_min(vmin, l);
  }
  cv::v_store(out_min, AllLanesMin(vmin));
}

// sum (=|+=) a (+ b + c), 16 lanes at a time, widening to 16 bits.
inline void AddToSum(uint16_t* sum, bool store, const uint8_t* a, const uint8_t* b, const uint8_t* c, int chunks) {
  for (int i = 0; i < chunks; ++i, sum += 16, a += 16) {
    cv::v_uint16x8 lo, hi, lo2, hi2;
    cv::v_expand(cv::v_load(a), lo, hi);
    if (b) {
      cv::v_expand(cv::v_load(b + 16 * i), lo2, hi2);
      lo = cv::v_add_wrap(lo, lo2);
      hi = cv::v_add_wrap(hi, hi2);
    }
    if (c) {
      cv::v_expand(cv::v_load(c + 16 * i), lo2, hi2);
      lo = cv::v_add_wrap(lo, lo2);
      hi = cv::v_add_wrap(hi, hi2);
    }
    if (!store) {
      lo = cv::v_add_wrap(lo, cv::v_load(sum));
      hi = cv::v_add_wrap(hi, cv::v_load(sum + 8));
    }
    cv::v_store(sum, lo);
    cv::v_store(sum + 8, hi);
  }
}

// out = (vertical ? vertical : 0) + a + b.
inline void FinishSum(uint16_t* out, const uint16_t* vertical, const uint8_t* a, const uint8_t* b, int chunks) {
  for (int i = 0; i < chunks; ++i, out += 16, a += 16, b += 16) {
    cv::v_uint16x8 lo, hi, lo2, hi2;
    cv::v_expand(cv::v_load(a), lo, hi);
    cv::v_expand(cv::v_load(b), lo2, hi2);
    lo = cv::v_add_wrap(lo, lo2);
    hi = cv::v_add_wrap(hi, hi2);
    if (vertical) {
      lo = cv::v_add_wrap(lo, cv::v_load(vertical + 16 * i));
      hi = cv::v_add_wrap(hi, cv::v_load(vertical + 16 * i + 8));
    }
    cv::v_store(out, lo);
    cv::v_store(out + 8, hi);
  }
}
#else
inline void PathStep(const uint8_t* prev, int o, const uint8_t* prev_min, uint8_t p1, const uint8_t* p2,
                     const uint8_t* cost, uint8_t* out, uint8_t* out_min, int chunks) {
  const uint8_t jump = Sat8(prev_min[0] + p2[0]);
  uint8_t m = 255;
  const uint8_t* q = prev + o;
  for (int k = 0; k < 16 * chunks; ++k) {
    const uint8_t t = std::min({q[k], Sat8(q[k - 1] + p1), Sat8(q[k + 1] + p1), jump});
    out[k] = Sat8(cost[k] + (t - prev_min[0]));
    m = std::min(m, out[k]);
  }
  std::memset(out_min, m, 16);
}

inline void AddToSum(uint16_t* sum, bool store, const uint8_t* a, const uint8_t* b, const uint8_t* c, int chunks) {
  for (int k = 0; k < 16 * chunks; ++k)
    sum[k] = static_cast<uint16_t>((store ? 0 : sum[k]) + a[k] + (b ? b[k] : 0) + (c ? c[k] : 0));
}

inline void FinishSum(uint16_t* out, const uint16_t* vertical, const uint8_t* a, const uint8_t* b, int chunks) {
  for (int k = 0; k < 16 * chunks; ++k) out[k] = static_cast<uint16_t>((vertical ? vertical[k] : 0) + a[k] + b[k]);
}
#endif

#if RAVEN_DENSE_SIMD
using P1Vector = cv::v_uint8x16;
inline P1Vector MakeP1(uint8_t p1) { return cv::v_setall_u8(p1); }
#else
using P1Vector = uint8_t;
inline P1Vector MakeP1(uint8_t p1) { return p1; }
#endif

// The left census codes of one row, interleaved: 8 bytes per pixel (plane p
// at byte p), so that the cost kernel broadcasts all of a pixel's planes
// from one 8-byte load (SSE2 has no byte broadcast: 4 instructions each
// otherwise). codes holds round_up(width, 16) * 8 bytes.
void InterleaveCodes(const CensusPlanes& left, int y, uint8_t* codes) {
  const int w = left.width, planes = left.planes;
#if RAVEN_DENSE_SIMD
  cv::v_uint8x16 p[8];
  for (int x = 0; x < w; x += 16) {
    // Rows are padded by >= 16 bytes: the last chunk may read past width.
    for (int i = 0; i < 8; ++i) p[i] = i < planes ? cv::v_load(left.Row(i, y) + x) : cv::v_setzero_u8();
    cv::v_uint8x16 a[8];
    for (int i = 0; i < 4; ++i) cv::v_zip(p[2 * i], p[2 * i + 1], a[2 * i], a[2 * i + 1]);
    cv::v_uint16x8 e[8];
    cv::v_zip(cv::v_reinterpret_as_u16(a[0]), cv::v_reinterpret_as_u16(a[2]), e[0], e[1]);
    cv::v_zip(cv::v_reinterpret_as_u16(a[1]), cv::v_reinterpret_as_u16(a[3]), e[2], e[3]);
    cv::v_zip(cv::v_reinterpret_as_u16(a[4]), cv::v_reinterpret_as_u16(a[6]), e[4], e[5]);
    cv::v_zip(cv::v_reinterpret_as_u16(a[5]), cv::v_reinterpret_as_u16(a[7]), e[6], e[7]);
    uint8_t* out = codes + 8 * x;
    for (int i = 0; i < 4; ++i) {
      cv::v_uint32x4 g0, g1;
      cv::v_zip(cv::v_reinterpret_as_u32(e[i]), cv::v_reinterpret_as_u32(e[4 + i]), g0, g1);
      cv::v_store(out + 32 * i, cv::v_reinterpret_as_u8(g0));
      cv::v_store(out + 32 * i + 16, cv::v_reinterpret_as_u8(g1));
    }
  }
#else
  for (int x = 0; x < w; ++x)
    for (int i = 0; i < 8; ++i) codes[8 * x + i] = i < planes ? left.Row(i, y)[x] : 0;
#endif
}

// One row of the cost volume: C(p, base + k) = Hamming distance of the two
// census codes, kInvalidCost where the lane is not a valid disparity.
template <int kPlanes>
void CostRow(const uint8_t* codes, const CensusPlanes& right, const SgmProblem& problem, int y, uint8_t* out) {
  static_assert(kPlanes >= 1 && kPlanes <= 8, "a census code has 1..8 bytes");
  const int w = problem.width, lanes = problem.lanes;
  const uint8_t* rrow[kPlanes];
  for (int p = 0; p < kPlanes; ++p) rrow[p] = right.Row(p, y);
#if RAVEN_DENSE_SIMD
  const int chunks = lanes / kSgmLanes;
  const cv::v_uint8x16 m55 = cv::v_setall_u8(0x55), m33 = cv::v_setall_u8(0x33), m0f = cv::v_setall_u8(0x0f);
  const cv::v_uint8x16 invalid = cv::v_setall_u8(kInvalidCost);
  const cv::v_int8x16 lane_index(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
#endif
  for (int x = 0; x < w; ++x, out += lanes) {
    const int b = problem.BandBase(x, y);
    // Valid lanes k in [lo, hi]: d = b + k <= max_disparity, 0 <= x - d < w.
    const int hi = std::min(problem.max_disparity, x) - b;
    const int lo = std::max(0, x - (w - 1) - b);
    // The right pixel x - b - k sits at reversed position (w-1-x) + b + k.
    const int j0 = (w - 1 - x) + b;
    if (hi < lo) {
      std::memset(out, kInvalidCost, lanes);
      continue;
    }
#if RAVEN_DENSE_SIMD
    // Bytes b0..b7 -> b0 b0 b1 b1 .. -> b0 x4 .. b3 x4 | b4 x4 .. b7 x4 ->
    // one 32-bit lane broadcast per plane.
    cv::v_uint8x16 doubled, unused;
    const cv::v_uint8x16 code = cv::v_load_low(codes + 8 * x);
    cv::v_zip(code, code, doubled, unused);
    cv::v_uint16x8 q0, q1;
    cv::v_zip(cv::v_reinterpret_as_u16(doubled), cv::v_reinterpret_as_u16(doubled), q0, q1);
    const cv::v_uint32x4 quads[2] = {cv::v_reinterpret_as_u32(q0), cv::v_reinterpret_as_u32(q1)};
    cv::v_uint8x16 lv[kPlanes];
    for (int p = 0; p < kPlanes; ++p) {
      switch (p & 3) {
        case 0: lv[p] = cv::v_reinterpret_as_u8(cv::v_broadcast_element<0>(quads[p >> 2])); break;
        case 1: lv[p] = cv::v_reinterpret_as_u8(cv::v_broadcast_element<1>(quads[p >> 2])); break;
        case 2: lv[p] = cv::v_reinterpret_as_u8(cv::v_broadcast_element<2>(quads[p >> 2])); break;
        default: lv[p] = cv::v_reinterpret_as_u8(cv::v_broadcast_element<3>(quads[p >> 2])); break;
      }
    }
    for (int c = 0; c < chunks; ++c) {
      const int k0 = c * kSgmLanes;
      if (k0 > hi || k0 + 15 < lo) {
        cv::v_store(out + k0, invalid);
        continue;
      }
      // Population count of XOR, bytewise: the first two halving steps per
      // plane give 4-bit counts (<= 4); three planes sum to <= 12 in a nibble
      // before the nibbles are folded into the byte total.
      cv::v_uint8x16 total = cv::v_setzero_u8();
      for (int p0 = 0; p0 < kPlanes; p0 += 3) {
        cv::v_uint8x16 nibbles = cv::v_setzero_u8();
        for (int p = p0; p < std::min(kPlanes, p0 + 3); ++p) {
          const cv::v_uint8x16 v = lv[p] ^ cv::v_load(rrow[p] + j0 + k0);
          const cv::v_uint8x16 half = cv::v_reinterpret_as_u8(cv::v_shr<1>(cv::v_reinterpret_as_u16(v)));
          const cv::v_uint8x16 pairs = cv::v_sub_wrap(v, half & m55);
          const cv::v_uint8x16 quarter = cv::v_reinterpret_as_u8(cv::v_shr<2>(cv::v_reinterpret_as_u16(pairs)));
          nibbles = cv::v_add_wrap(nibbles, cv::v_add_wrap(pairs & m33, quarter & m33));
        }
        const cv::v_uint8x16 high = cv::v_reinterpret_as_u8(cv::v_shr<4>(cv::v_reinterpret_as_u16(nibbles)));
        total = cv::v_add_wrap(total, cv::v_add_wrap(nibbles & m0f, high & m0f));
      }
      if (lo > k0 || hi < k0 + 15) {
        const cv::v_int8x16 lo_v = cv::v_setall_s8(static_cast<int8_t>(std::clamp(lo - k0, -1, 16)));
        const cv::v_int8x16 hi_v = cv::v_setall_s8(static_cast<int8_t>(std::clamp(hi - k0, -1, 16)));
        const cv::v_int8x16 valid = (lane_index >= lo_v) & (lane_index <= hi_v);
        total = cv::v_select(cv::v_reinterpret_as_u8(valid), total, invalid);
      }
      cv::v_store(out + k0, total);
    }
#else
    for (int k = 0; k < lanes; ++k) {
      if (k < lo || k > hi) {
        out[k] = kInvalidCost;
        continue;
      }
      int count = 0;
      for (int p = 0; p < kPlanes; ++p)
        count += std::popcount(static_cast<unsigned>(codes[8 * x + p] ^ rrow[p][j0 + k]));
      out[k] = static_cast<uint8_t>(count);
    }
#endif
  }
}

void CostRowForPlanes(const uint8_t* codes, const CensusPlanes& right, const SgmProblem& problem, int y,
                      uint8_t* out) {
  switch (right.planes) {
    case 1: CostRow<1>(codes, right, problem, y, out); break;
    case 2: CostRow<2>(codes, right, problem, y, out); break;
    case 3: CostRow<3>(codes, right, problem, y, out); break;
    case 4: CostRow<4>(codes, right, problem, y, out); break;
    case 5: CostRow<5>(codes, right, problem, y, out); break;
    case 6: CostRow<6>(codes, right, problem, y, out); break;
    case 7: CostRow<7>(codes, right, problem, y, out); break;
    default: CostRow<8>(codes, right, problem, y, out); break;
  }
}

}  // namespace

std::string SgmProblem::Check() const {
  if (width < 1 || height < 1)
    return "width and height must be >= 1, got " + std::to_string(width) + "x" + std::to_string(height);
  if (min_disparity > max_disparity)
    return "min_disparity (" + std::to_string(min_disparity) + ") must be <= max_disparity (" +
           std::to_string(max_disparity) + ")";
  if (lanes < kSgmLanes || lanes % kSgmLanes != 0)
    return "lanes must be a positive multiple of 16, got " + std::to_string(lanes);
  if (!band_base && min_disparity + lanes - 1 < max_disparity)
    return "lanes (" + std::to_string(lanes) + ") must cover the range [" + std::to_string(min_disparity) + ", " +
           std::to_string(max_disparity) + "] when there is no band_base";
  if (!guide || guide_step < static_cast<size_t>(width)) return "guide image missing or its step too small";
  if (paths != 2 && paths != 4 && paths != 8) return "paths must be 2, 4 or 8, got " + std::to_string(paths);
  if (p1 > kMaxP2) return "p1 must be <= " + std::to_string(kMaxP2) + ", got " + std::to_string(p1);
  for (int g = 0; g < 256; ++g)
    if (p2_by_gradient[g] > kMaxP2)
      return "p2_by_gradient[" + std::to_string(g) + "] must be <= " + std::to_string(kMaxP2) + ", got " +
             std::to_string(p2_by_gradient[g]);
  return {};
}

int RightCensusPadLeft(const SgmProblem& problem) { return 16 + std::max(0, -problem.min_disparity); }
int RightCensusPadRight(const SgmProblem& problem) {
  return 16 + std::max(0, problem.max_disparity + problem.lanes);
}

void CostVolumeReference(const std::vector<uint64_t>& census_left, const std::vector<uint64_t>& census_right,
                         const SgmProblem& problem, std::vector<uint8_t>& cost) {
  CheckProblem(problem);
  const int w = problem.width, h = problem.height, lanes = problem.lanes;
  const size_t pixels = static_cast<size_t>(w) * h;
  if (census_left.size() != pixels || census_right.size() != pixels)
    throw std::invalid_argument("CostVolumeReference: census images do not match the problem size");
  cost.assign(pixels * lanes, kInvalidCost);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t p = static_cast<size_t>(y) * w + x;
      const int b = problem.BandBase(x, y);
      for (int k = 0; k < lanes; ++k) {
        const int d = b + k;
        const int xr = x - d;
        if (d > problem.max_disparity || xr < 0 || xr >= w) continue;
        cost[p * lanes + k] =
            static_cast<uint8_t>(std::popcount(census_left[p] ^ census_right[static_cast<size_t>(y) * w + xr]));
      }
    }
  }
}

void AggregateReference(const std::vector<uint8_t>& cost, const SgmProblem& problem, std::vector<uint16_t>& sum) {
  CheckProblem(problem);
  const int w = problem.width, h = problem.height, lanes = problem.lanes;
  const size_t pixels = static_cast<size_t>(w) * h;
  if (cost.size() != pixels * lanes) throw std::invalid_argument("AggregateReference: cost volume size mismatch");
  // Path directions r (the direction of travel; the previous pixel is p - r).
  static constexpr int kDirections[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  sum.assign(pixels * lanes, 0);
  std::vector<uint8_t> path(pixels * lanes);
  const auto guide = [&](int x, int y) { return static_cast<int>(problem.guide[y * problem.guide_step + x]); };
  for (int r = 0; r < problem.paths; ++r) {
    const int dx = kDirections[r][0], dy = kDirections[r][1];
    for (int i = 0; i < h; ++i) {
      const int y = dy >= 0 ? i : h - 1 - i;
      for (int j = 0; j < w; ++j) {
        const int x = dx >= 0 ? j : w - 1 - j;
        const size_t p = static_cast<size_t>(y) * w + x;
        const int qx = x - dx, qy = y - dy;
        const bool inside = qx >= 0 && qx < w && qy >= 0 && qy < h;
        const size_t q = inside ? static_cast<size_t>(qy) * w + qx : 0;
        // L(p-r, absolute disparity d), 255 outside its band or the image.
        const int q_base = inside ? problem.BandBase(qx, qy) : 0;
        const auto previous = [&](int d) -> int {
          const int k = d - q_base;
          return inside && k >= 0 && k < lanes ? path[q * lanes + k] : 255;
        };
        int prev_min = 255;
        if (inside)
          for (int k = 0; k < lanes; ++k) prev_min = std::min<int>(prev_min, path[q * lanes + k]);
        const int p2 = problem.p2_by_gradient[inside ? std::abs(guide(x, y) - guide(qx, qy)) : 0];
        const int base = problem.BandBase(x, y);
        for (int k = 0; k < lanes; ++k) {
          const int d = base + k;
          const int t = std::min({previous(d), static_cast<int>(Sat8(previous(d - 1) + problem.p1)),
                                  static_cast<int>(Sat8(previous(d + 1) + problem.p1)),
                                  static_cast<int>(Sat8(prev_min + p2))});
          const uint8_t l = Sat8(cost[p * lanes + k] + (t - prev_min));
          path[p * lanes + k] = l;
          sum[p * lanes + k] = static_cast<uint16_t>(sum[p * lanes + k] + l);
        }
      }
    }
  }
}

void SgmAggregator::Prepare(const SgmProblem& problem, WorkerPool& pool, bool volumes) {
  const int w = problem.width, lanes = problem.lanes, threads = pool.size();
  volume_size_ = static_cast<size_t>(w) * problem.height * lanes;
  // The full cost volume is needed by the vertical sweeps (or asked for);
  // the full sum when it is asked for, or to carry the sweeps' part to the
  // horizontal pass.
  const bool sweeps = problem.paths > 2;
  const size_t cost_size = volumes || sweeps ? volume_size_ : 0;
  const size_t sum_size = volumes || sweeps ? volume_size_ : 0;
  if (cost_.size() < cost_size) cost_.resize(cost_size);
  if (sum_.size() < sum_size) sum_.resize(sum_size);
  const size_t row_lanes = static_cast<size_t>(w) * lanes;
  const int pad = SlotPad(problem);
  const bool geometry_changed = w != width_ || lanes != lanes_ || pad != slot_pad_;
  width_ = w;
  lanes_ = lanes;
  slot_pad_ = pad;
  slot_stride_ = lanes + 2 * pad;
  const size_t row_bytes = static_cast<size_t>(w + 2) * slot_stride_;
  // Path rows: everything 255 but the lanes the kernels write, so that the
  // pads read as "outside the band" and the two border slots (x = -1 and
  // x = width) as path starts.
  const auto prepare_rows = [&](PathRows& r) {
    r.values.assign(row_bytes, 255);
    r.minima.assign(static_cast<size_t>(w + 2) * 16, 255);
  };
  // Each thread's own rows (path rows, cost and sum rows, codes) are made
  // by that thread: made by the caller, next to each other, the two
  // threads' horizontal passes ran at half speed together (1.9x the time
  // of either alone, measured at 640x480), where the same rows made by
  // their own threads do not slow each other at all.
  const bool per_thread_changed = geometry_changed || horizontal_.size() != 4 * static_cast<size_t>(threads) ||
                                  row_cost_.size() != static_cast<size_t>(threads) ||
                                  (threads > 0 && row_cost_[0].size() < 2 * row_lanes);
  if (per_thread_changed) {
    horizontal_.resize(4 * static_cast<size_t>(threads));
    row_cost_.resize(threads);
    row_sum_.resize(threads);
    codes_.resize(threads);
    pool.Run([&](int t) {
      for (int i = 0; i < 4; ++i) {
        PathRows fresh;  // new storage from this thread's allocator
        prepare_rows(fresh);
        horizontal_[4 * t + i] = std::move(fresh);
      }
      std::vector<uint8_t>(2 * row_lanes).swap(row_cost_[t]);
      std::vector<uint16_t>(2 * row_lanes).swap(row_sum_[t]);
      std::vector<uint8_t>(static_cast<size_t>(RoundUp16(w)) * 8).swap(codes_[t]);
    });
  }
  // The sweeps' path rows, per column strip (its columns and one border
  // slot each side), made by the strip's own thread for the same reason.
  const int strips = SweepStrips(w, threads);
  if (sweeps && (vertical_.size() != static_cast<size_t>(strips) * 12 || geometry_changed)) {
    vertical_.resize(static_cast<size_t>(strips) * 12);
    pool.Run([&](int t) {
      if (t >= strips) return;
      const int slots = StripX0(w, t + 1, strips) - StripX0(w, t, strips) + 2;
      for (int i = 0; i < 12; ++i) {
        PathRows fresh;
        fresh.values.assign(static_cast<size_t>(slots) * slot_stride_, 255);
        fresh.minima.assign(static_cast<size_t>(slots) * 16, 255);
        vertical_[12 * static_cast<size_t>(t) + i] = std::move(fresh);
      }
    });
  }
  if (progress_size_ < 2 * threads) {
    progress_ = std::make_unique<std::atomic<int>[]>(2 * threads);
    progress_size_ = 2 * threads;
  }
}

// The horizontal paths of kRows rows at once: the left-to-right and
// right-to-left recurrences of each row are chains of dependent steps (each
// waits for the previous pixel's result and its minimum); interleaving
// 2 * kRows independent chains lets the CPU overlap their latencies.
template <int kRows>
void SgmAggregator::HorizontalRows(const SgmProblem& problem, int thread, int y, const uint8_t* const* cost_rows,
                                   uint16_t* const* sum_rows, bool add_vertical) {
  const int w = problem.width, lanes = problem.lanes, chunks = lanes / kSgmLanes;
  const P1Vector vp1 = MakeP1(problem.p1);
  const uint8_t* p2 = p2_vectors_.data();
  PathRows* lr[kRows];
  PathRows* rl[kRows];
  const uint8_t* g[kRows];
  const int16_t* band[kRows];
  for (int r = 0; r < kRows; ++r) {
    lr[r] = &horizontal_[4 * thread + 2 * r];
    rl[r] = &horizontal_[4 * thread + 2 * r + 1];
    g[r] = problem.guide + (y + r) * problem.guide_step;
    band[r] = problem.band_base ? problem.band_base + static_cast<size_t>(y + r) * w : nullptr;
  }
  for (int i = 0; i < w; ++i) {
    const int x = i, xr = w - 1 - i;
    for (int r = 0; r < kRows; ++r) {
      // Left to right: the previous pixel is x - 1 (slot -1 is the path start).
      int o = 0, grad = 0;
      if (x > 0) {
        if (band[r]) o = BandOffset(band[r][x] - band[r][x - 1], lanes);
        grad = std::abs(g[r][x] - g[r][x - 1]);
      }
      PathStep(Slot(*lr[r], x - 1), o, Minimum(*lr[r], x - 1), vp1, p2 + 16 * grad, cost_rows[r] + x * lanes,
               Slot(*lr[r], x), Minimum(*lr[r], x), chunks);
      // Right to left: the previous pixel is xr + 1.
      o = 0;
      grad = 0;
      if (xr < w - 1) {
        if (band[r]) o = BandOffset(band[r][xr] - band[r][xr + 1], lanes);
        grad = std::abs(g[r][xr] - g[r][xr + 1]);
      }
      PathStep(Slot(*rl[r], xr + 1), o, Minimum(*rl[r], xr + 1), vp1, p2 + 16 * grad, cost_rows[r] + xr * lanes,
               Slot(*rl[r], xr), Minimum(*rl[r], xr), chunks);
    }
  }
  for (int r = 0; r < kRows; ++r) {
    const uint16_t* vertical = add_vertical ? sum_.data() + static_cast<size_t>(y + r) * w * lanes : nullptr;
    for (int x = 0; x < w; ++x)
      FinishSum(sum_rows[r] + x * lanes, vertical ? vertical + x * lanes : nullptr, Slot(*lr[r], x), Slot(*rl[r], x),
                chunks);
  }
}

void SgmAggregator::CostRows(const CensusPlanes& left, const CensusPlanes& right, const SgmProblem& problem,
                             int thread, int y, int rows, uint8_t* const* cost_rows) {
  uint8_t* codes = codes_[thread].data();
  for (int r = 0; r < rows; ++r) {
    InterleaveCodes(left, y + r, codes);
    CostRowForPlanes(codes, right, problem, y + r, cost_rows[r]);
  }
}

void SgmAggregator::HorizontalStrip(const CensusPlanes& left, const CensusPlanes& right, const SgmProblem& problem,
                                    int thread, int y0, int y1, bool volumes, SgmRowSink* sink) {
  const int w = problem.width, lanes = problem.lanes;
  const size_t row_lanes = static_cast<size_t>(w) * lanes;
  const bool sweeps = problem.paths > 2;
  for (int y = y0; y < y1; y += 2) {
    const int rows = std::min(2, y1 - y);
    uint8_t* cost_rows[2];
    uint16_t* sum_rows[2];
    for (int r = 0; r < rows; ++r) {
      // With sweeps the cost volume is complete already; else cost rows are
      // made here, in the volume only when it is asked for.
      cost_rows[r] = sweeps || volumes ? cost_.data() + (y + r) * row_lanes : row_cost_[thread].data() + r * row_lanes;
      sum_rows[r] = volumes ? sum_.data() + (y + r) * row_lanes : row_sum_[thread].data() + r * row_lanes;
    }
    if (!sweeps) CostRows(left, right, problem, thread, y, rows, cost_rows);
    if (rows == 2)
      HorizontalRows<2>(problem, thread, y, cost_rows, sum_rows, sweeps);
    else
      HorizontalRows<1>(problem, thread, y, cost_rows, sum_rows, sweeps);
    if (sink)
      for (int r = 0; r < rows; ++r) sink->Row(thread, y + r, sum_rows[r]);
  }
}

void SgmAggregator::Sweep(const SgmProblem& problem, int strip, int strips, bool down) {
  const int w = problem.width, h = problem.height, lanes = problem.lanes, chunks = lanes / kSgmLanes;
  const int x0 = StripX0(w, strip, strips), x1 = StripX0(w, strip + 1, strips);
  const bool diagonals = problem.paths == 8;
  std::atomic<int>* progress = progress_.get() + (down ? 0 : strips);
  const int dir = down ? 0 : 1;
  // Each strip's own path rows, [strip][down/up][path][parity], with slots
  // for columns x0 - 1 .. x1 (the two outer ones 255: path starts, or the
  // neighbour's border column, read from the neighbour's rows).
  const auto rows = [&](int s, int path, int parity) -> PathRows& {
    return vertical_[((static_cast<size_t>(s) * 2 + dir) * 3 + path) * 2 + parity];
  };
  // Slot and minimum of column x in rows whose strip starts at column origin.
  const auto slot = [&](PathRows& r, int origin, int x) {
    return r.values.data() + (x - origin + 1) * slot_stride_ + slot_pad_;
  };
  const auto minimum = [&](PathRows& r, int origin, int x) { return r.minima.data() + (x - origin + 1) * 16; };
  // The sweep starts from "row -1": every path value 255. The neighbours
  // read these rows only once this strip has done its first row.
  for (int path = 0; path < 3; ++path)
    for (int parity = 0; parity < 2; ++parity) {
      PathRows& r = rows(strip, path, parity);
      std::fill(r.values.begin(), r.values.end(), uint8_t{255});
      std::fill(r.minima.begin(), r.minima.end(), uint8_t{255});
    }
  const auto wait_for = [&](int neighbour, int rows_done) {
    while (progress[neighbour].load(std::memory_order_acquire) < rows_done) std::this_thread::yield();
  };
  const P1Vector vp1 = MakeP1(problem.p1);
  const uint8_t* p2 = p2_vectors_.data();
  for (int i = 0; i < h; ++i) {
    const int y = down ? i : h - 1 - i;
    const int yq = down ? y - 1 : y + 1;  // the previous row on these paths
    // The diagonals read the neighbouring strips' border pixels of the
    // previous row; and this row overwrites the row before that (two rows
    // alternate), which the neighbours read while doing the previous row.
    if (diagonals && i > 0) {
      if (strip > 0) wait_for(strip - 1, i);
      if (strip < strips - 1) wait_for(strip + 1, i);
    }
    const int parity = i & 1;
    PathRows& v_prev = rows(strip, 0, parity ^ 1);
    PathRows& v_cur = rows(strip, 0, parity);
    PathRows& a_prev = rows(strip, 1, parity ^ 1);
    PathRows& a_cur = rows(strip, 1, parity);
    PathRows& b_prev = rows(strip, 2, parity ^ 1);
    PathRows& b_cur = rows(strip, 2, parity);
    // Where the diagonals' previous pixel lies in a neighbouring strip
    // (after the first row), its rows hold it.
    const int left_strip = strip > 0 && i > 0 ? strip - 1 : strip;
    const int right_strip = strip < strips - 1 && i > 0 ? strip + 1 : strip;
    PathRows& a_prev_left = rows(left_strip, 1, parity ^ 1);
    PathRows& b_prev_right = rows(right_strip, 2, parity ^ 1);
    const int left_origin = StripX0(w, left_strip, strips), right_origin = StripX0(w, right_strip, strips);
    const uint8_t* g = problem.guide + y * problem.guide_step;
    // On the first row every previous pixel is a path start (all 255):
    // gradient 0 and band offset 0, as in the reference.
    const uint8_t* gq = i > 0 ? problem.guide + yq * problem.guide_step : g;
    const int16_t* band = problem.band_base ? problem.band_base + static_cast<size_t>(y) * w : nullptr;
    const int16_t* band_q = band && i > 0 ? problem.band_base + static_cast<size_t>(yq) * w : band;
    const uint8_t* cost_row = cost_.data() + static_cast<size_t>(y) * w * lanes;
    uint16_t* sum_row = sum_.data() + static_cast<size_t>(y) * w * lanes;
    for (int x = x0; x < x1; ++x) {
      const uint8_t* cost = cost_row + x * lanes;
      // Straight up or down: previous pixel (x, yq).
      const int o = band ? BandOffset(band[x] - band_q[x], lanes) : 0;
      PathStep(slot(v_prev, x0, x), o, minimum(v_prev, x0, x), vp1, p2 + 16 * std::abs(g[x] - gq[x]), cost,
               slot(v_cur, x0, x), minimum(v_cur, x0, x), chunks);
      if (!diagonals) {
        AddToSum(sum_row + x * lanes, down, slot(v_cur, x0, x), nullptr, nullptr, chunks);
        continue;
      }
      // Diagonals: previous pixels (x - 1, yq) and (x + 1, yq); past the
      // image's sides the border slots are path starts.
      int oa = 0, ga = 0, ob = 0, gb = 0;
      if (i > 0 && x > 0) {
        if (band) oa = BandOffset(band[x] - band_q[x - 1], lanes);
        ga = std::abs(g[x] - gq[x - 1]);
      }
      if (i > 0 && x < w - 1) {
        if (band) ob = BandOffset(band[x] - band_q[x + 1], lanes);
        gb = std::abs(g[x] - gq[x + 1]);
      }
      PathRows& ap = x == x0 ? a_prev_left : a_prev;
      const int as = x == x0 ? left_origin : x0;
      PathRows& bp = x == x1 - 1 ? b_prev_right : b_prev;
      const int bs = x == x1 - 1 ? right_origin : x0;
      PathStep(slot(ap, as, x - 1), oa, minimum(ap, as, x - 1), vp1, p2 + 16 * ga, cost, slot(a_cur, x0, x),
               minimum(a_cur, x0, x), chunks);
      PathStep(slot(bp, bs, x + 1), ob, minimum(bp, bs, x + 1), vp1, p2 + 16 * gb, cost, slot(b_cur, x0, x),
               minimum(b_cur, x0, x), chunks);
      AddToSum(sum_row + x * lanes, down, slot(v_cur, x0, x), slot(a_cur, x0, x), slot(b_cur, x0, x),
               chunks);
    }
    progress[strip].store(i + 1, std::memory_order_release);
  }
}

void SgmAggregator::Run(const CensusPlanes& left, const CensusPlanes& right, const SgmProblem& problem,
                        WorkerPool& pool, SgmRowSink* sink) {
  CheckProblem(problem);
  if (left.width != problem.width || left.height != problem.height || right.width != problem.width ||
      right.height != problem.height || left.planes != right.planes || left.reversed || !right.reversed ||
      left.planes < 1)
    throw std::invalid_argument("SgmAggregator: census planes do not match the problem");
  if (right.pad_left < RightCensusPadLeft(problem) || right.pad_right < RightCensusPadRight(problem))
    throw std::invalid_argument("SgmAggregator: right census planes are not padded enough for the disparity range");
  const int threads = pool.size();
  const bool volumes = sink == nullptr;
  Prepare(problem, pool, volumes);
  volumes_valid_ = volumes;
  for (int g = 0; g < 256; ++g) std::memset(p2_vectors_.data() + 16 * g, problem.p2_by_gradient[g], 16);
  const int h = problem.height, w = problem.width;
  const auto strip = [&](int t, int n) {
    return std::pair<int, int>(static_cast<int>(static_cast<long>(t) * n / threads),
                               static_cast<int>(static_cast<long>(t + 1) * n / threads));
  };
  if (problem.paths > 2) {
    // The cost volume first: the vertical sweeps walk down its columns.
    pool.Run([&](int t) {
      const auto [y0, y1] = strip(t, h);
      const size_t row_lanes = static_cast<size_t>(w) * problem.lanes;
      for (int y = y0; y < y1; y += 2) {
        const int rows = std::min(2, y1 - y);
        uint8_t* cost_rows[2] = {cost_.data() + y * row_lanes, cost_.data() + (y + rows - 1) * row_lanes};
        CostRows(left, right, problem, t, y, rows, cost_rows);
      }
    });
    const int strips = SweepStrips(w, threads);
    for (int i = 0; i < 2 * strips; ++i) progress_[i].store(0, std::memory_order_relaxed);
    pool.Run([&](int t) {
      if (t >= strips) return;
      Sweep(problem, t, strips, /*down=*/true);
      Sweep(problem, t, strips, /*down=*/false);
    });
  }
  // Rows: the horizontal paths complete S row by row, each handed over while
  // it is still in this thread's cache.
  pool.Run([&](int t) {
    const auto [y0, y1] = strip(t, h);
    HorizontalStrip(left, right, problem, t, y0, y1, volumes, sink);
  });
}

}  // namespace raven::dense
