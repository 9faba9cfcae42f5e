#include "raven/dense/disparity_select.h"

#include <algorithm>
#include <bit>
#include <cstdlib>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/dense/simd_util.h"

namespace raven::dense {
namespace {

// Vertex offset in (-0.5, 0.5) from the costs at d - 1, d, d + 1 (c0 the
// minimum).
// Lanes of an 8-lane chunk within one lane of lane e (e = -1..8, relative to
// the chunk) set to INT16_MAX, so that a max() drops them from the search
// for the second best; 0 elsewhere (S >= 0 stays as it is).
struct NearMasks {
  int16_t lanes[10][8];     // INT16_MAX: for max() with signed costs
  uint16_t all_ones[10][8];  // 0xffff: for or() with keys
  constexpr NearMasks() : lanes{}, all_ones{} {
    for (int e = -1; e <= 8; ++e)
      for (int j = 0; j < 8; ++j) {
        const bool near = j - e >= -1 && j - e <= 1;
        lanes[e + 1][j] = near ? 0x7fff : 0;
        all_ones[e + 1][j] = near ? 0xffff : 0;
      }
  }
};
constexpr NearMasks kNearMasks;

float SubpixelOffset(Subpixel mode, int cm, int c0, int cp) {
  switch (mode) {
    case Subpixel::kNone:
      return 0.0f;
    case Subpixel::kParabola: {
      const int den = cm + cp - 2 * c0;
      return den > 0 ? static_cast<float>(cm - cp) / (2.0f * den) : 0.0f;
    }
    case Subpixel::kEquiangular: {
      const int den = std::max(cm - c0, cp - c0);
      return den > 0 ? static_cast<float>(cm - cp) / (2.0f * den) : 0.0f;
    }
  }
  return 0.0f;
}

}  // namespace

void SelectRow(const uint16_t* sum_row, const SgmProblem& problem, const SelectParams& params, int y,
               cv::Mat& disparity, cv::Mat& winner, cv::Mat& status, cv::Mat* right_winner,
               std::vector<int16_t>& scratch) {
  const int w = problem.width, lanes = problem.lanes;
  // A lane whose cost was kInvalidCost sums to exactly paths * 255; valid
  // lanes stay below (every L <= 254, sgm.h).
  const int saturated = problem.paths * 255;
  const int u = params.uniqueness_percent;
  // Right winners: right pixel xr at reversed position j = w - 1 - xr, so that
  // the lanes of one left pixel (xr = x - base - k) are consecutive
  // positions; positions outside [0, w) are right columns outside the image,
  // kept as slack.
  const int pad_left = std::max(0, -problem.min_disparity) + 8;
  const int span = pad_left + w + std::max(0, problem.max_disparity) + lanes + 8;
  if (right_winner) scratch.resize(2 * static_cast<size_t>(span));
  int16_t* best_r = right_winner ? scratch.data() + pad_left : nullptr;
  int16_t* disp_r = right_winner ? scratch.data() + span + pad_left : nullptr;
#if RAVEN_DENSE_SIMD
  const cv::v_int16x8 lane_index(0, 1, 2, 3, 4, 5, 6, 7);
  const cv::v_int16x8 big = cv::v_setall_s16(std::numeric_limits<int16_t>::max());
  const cv::v_int16x8 eight = cv::v_setall_s16(8);
  // Winner and its lane in one minimum: key = S << shift | k, whenever
  // that fits 16 bits (S <= paths * 255; 2 or 4 paths with 16 to 64 lanes),
  // so that no second pass has to look for where the minimum was. Among
  // equal costs the smallest k wins, as in the plain search.
  int shift = 0;
  while ((1 << shift) < lanes) ++shift;
  const bool keyed = lanes <= 256 && ((saturated << shift) | ((1 << shift) - 1)) <= 0xffff;
  cv::v_uint16x8 chunk_index[32];
  if (keyed)
    for (int c = 0; c < lanes; c += 8)
      chunk_index[c / 8] = cv::v_reinterpret_as_u16(lane_index) + cv::v_setall_u16(static_cast<uint16_t>(c));
  const unsigned lane_mask = (1u << shift) - 1;
#endif
  {
    float* out = disparity.ptr<float>(y);
    int16_t* win = winner.ptr<int16_t>(y);
    uint8_t* st = status.ptr<uint8_t>(y);
    if (right_winner) {
      std::fill(scratch.begin(), scratch.begin() + span, std::numeric_limits<int16_t>::max());
      std::fill(scratch.begin() + span, scratch.end(), kNoDisparity);
    }
    for (int x = 0; x < w; ++x) {
      // S <= 8 * 255 fits int16: signed compares and minima are native SSE2.
      const int16_t* s = reinterpret_cast<const int16_t*>(sum_row + static_cast<size_t>(x) * lanes);
      const int base = problem.BandBase(x, y);
      int best = 0, k = 0, second = std::numeric_limits<int16_t>::max();
#if RAVEN_DENSE_SIMD
      if (keyed) {
        const uint16_t* us = sum_row + static_cast<size_t>(x) * lanes;
        cv::v_uint16x8 keys[32];
        keys[0] = (cv::v_load(us) << shift) | chunk_index[0];
        cv::v_uint16x8 km = keys[0];
        for (int c = 8; c < lanes; c += 8) {
          keys[c / 8] = (cv::v_load(us + c) << shift) | chunk_index[c / 8];
          km = cv::v_min(km, keys[c / 8]);
        }
        const unsigned key = cv::v_reduce_min(km);
        best = static_cast<int>(key >> shift);
        k = static_cast<int>(key & lane_mask);
        if (u > 0 && best < saturated) {
          cv::v_uint16x8 m2 = cv::v_setall_u16(0xffff);
          for (int c = 0; c < lanes; c += 8) {
            cv::v_uint16x8 v = keys[c / 8];
            const int e = k - c;
            if (e >= -1 && e <= 8) v = v | cv::v_load(kNearMasks.all_ones[e + 1]);
            m2 = cv::v_min(m2, v);
          }
          second = static_cast<int>(cv::v_reduce_min(m2) >> shift);
        }
      } else {
      cv::v_int16x8 m = cv::v_load(s);
      for (int c = 8; c < lanes; c += 8) m = cv::v_min(m, cv::v_load(s + c));
      best = cv::v_reduce_min(m);
      const cv::v_int16x8 vbest = cv::v_setall_s16(static_cast<int16_t>(best));
      for (int c = 0; c < lanes; c += 8) {
        const int bits = cv::v_signmask(cv::v_load(s + c) == vbest);
        if (bits) {
          k = c + std::countr_zero(static_cast<unsigned>(bits));
          break;
        }
      }
      if (u > 0 && best < saturated) {
        cv::v_int16x8 m2 = big;
        for (int c = 0; c < lanes; c += 8) {
          cv::v_int16x8 v = cv::v_load(s + c);
          const int e = k - c;
          if (e >= -1 && e <= 8) v = cv::v_max(v, cv::v_load(kNearMasks.lanes[e + 1]));
          m2 = cv::v_min(m2, v);
        }
        second = cv::v_reduce_min(m2);
      }
      }
#else
      best = s[0];
      for (int i = 1; i < lanes; ++i)
        if (s[i] < best) {
          best = s[i];
          k = i;
        }
      if (u > 0 && best < saturated)
        for (int i = 0; i < lanes; ++i)
          if (std::abs(i - k) > 1) second = std::min<int>(second, s[i]);
#endif
      if (best >= saturated) {
        out[x] = kUnknownDisparity;
        win[x] = kNoDisparity;
        st[x] = static_cast<uint8_t>(PixelStatus::kNoCandidate);
        continue;
      }
      const int d = base + k;
      win[x] = static_cast<int16_t>(d);
      // A winner on the band's edge, where the band does not end at the
      // search range's edge, may be the slope down to a better disparity
      // outside the band: not trusted.
      if ((k == 0 && d > problem.min_disparity) || (k == lanes - 1 && d < problem.max_disparity)) {
        out[x] = kUnknownDisparity;
        st[x] = static_cast<uint8_t>(PixelStatus::kBandEdge);
        continue;
      }
      if (u > 0 && second * (100 - u) < best * 100) {
        out[x] = kUnknownDisparity;
        st[x] = static_cast<uint8_t>(PixelStatus::kNotUnique);
        continue;
      }
      float dsub = static_cast<float>(d);
      if (k > 0 && k < lanes - 1 && s[k - 1] < saturated && s[k + 1] < saturated)
        dsub += SubpixelOffset(params.subpixel, s[k - 1], best, s[k + 1]);
      out[x] = dsub;
      st[x] = static_cast<uint8_t>(PixelStatus::kValid);
    }
    if (right_winner) {
      // Scatter every left pixel's costs onto the right pixels they match,
      // keeping the smallest (strictly: among equal costs the first one met in
      // this fixed order stays). Pixels 8 apart in turn: for equal bands the
      // second 8 lanes of pixel x + 8 land exactly on the first 8 of pixel x,
      // so each load meets a whole earlier store (store forwarding), where
      // neighbouring pixels would overlap it by all but one lane and stall.
      for (int phase = 0; phase < 8; ++phase) {
        for (int x = phase; x < w; x += 8) {
          const int16_t* s = reinterpret_cast<const int16_t*>(sum_row + static_cast<size_t>(x) * lanes);
          const int base = problem.BandBase(x, y);
          int16_t* bj = best_r + (w - 1 - x) + base;
          int16_t* dj = disp_r + (w - 1 - x) + base;
#if RAVEN_DENSE_SIMD
          cv::v_int16x8 dv = lane_index + cv::v_setall_s16(static_cast<int16_t>(base));
          for (int c = 0; c < lanes; c += 8, dv = dv + eight) {
            const cv::v_int16x8 v = cv::v_load(s + c);
            const cv::v_int16x8 old = cv::v_load(bj + c);
            const cv::v_int16x8 better = v < old;
            cv::v_store(bj + c, cv::v_select(better, v, old));
            cv::v_store(dj + c, cv::v_select(better, dv, cv::v_load(dj + c)));
          }
#else
          for (int i = 0; i < lanes; ++i)
            if (s[i] < bj[i]) {
              bj[i] = s[i];
              dj[i] = static_cast<int16_t>(base + i);
            }
#endif
        }
      }
      int16_t* r = right_winner->ptr<int16_t>(y);
      for (int xr = 0; xr < w; ++xr) r[xr] = disp_r[w - 1 - xr];
    }
  }
}

void SelectRows(const uint16_t* sum, const SgmProblem& problem, const SelectParams& params, int y0, int y1,
                cv::Mat& disparity, cv::Mat& winner, cv::Mat& status, cv::Mat* right_winner,
                std::vector<int16_t>& scratch) {
  const size_t row_lanes = static_cast<size_t>(problem.width) * problem.lanes;
  for (int y = y0; y < y1; ++y)
    SelectRow(sum + y * row_lanes, problem, params, y, disparity, winner, status, right_winner, scratch);
}

void LeftRightCheckRows(const cv::Mat& winner, const cv::Mat& right_winner, int tolerance_px, int y0, int y1,
                        cv::Mat& disparity, cv::Mat& status) {
  const int w = winner.cols;
  for (int y = y0; y < y1; ++y) {
    const int16_t* win = winner.ptr<int16_t>(y);
    const int16_t* rwin = right_winner.ptr<int16_t>(y);
    float* out = disparity.ptr<float>(y);
    uint8_t* st = status.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (st[x] != static_cast<uint8_t>(PixelStatus::kValid)) continue;
      const int d = win[x];
      const int xr = x - d;
      // Valid winners have 0 <= x - d < w (sgm.h), so xr is in the image.
      const int dr = rwin[xr];
      if (dr != kNoDisparity && std::abs(dr - d) <= tolerance_px) continue;
      out[x] = kUnknownDisparity;
      st[x] = static_cast<uint8_t>(dr != kNoDisparity && dr > d ? PixelStatus::kOccluded : PixelStatus::kMismatch);
    }
  }
}

}  // namespace raven::dense
