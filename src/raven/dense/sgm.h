// Semi-global matching (Hirschmüller, "Stereo processing by semiglobal
// matching and mutual information", PAMI 2008): the per-pixel cost volume of
// census Hamming distances, aggregated along 2, 4 or 8 straight paths
//
//   L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d-1) + P1,
//                             L_r(p-r, d+1) + P1, min_i L_r(p-r, i) + P2)
//               - min_i L_r(p-r, i)                         (his eq. 13)
//   S(p, d)   = sum_r L_r(p, d)                              (his eq. 14)
//
// with P2 lowered where the left image has an edge between p-r and p, so that
// depth may jump where intensity does.
//
// Arithmetic is defined in saturating 8 bits per path (C <= 64, P2 <= 190,
// so L stays below 255 on every valid disparity) and 16 bits for the sum,
// exactly as the vectorised kernel computes it: 16 disparities per 128-bit
// register (OpenCV universal intrinsics at baseline width: SSE2 on x86-64,
// NEON on ARM; a scalar loop where there are none). The reference functions below compute the same numbers one
// disparity at a time, path by path, and the tests hold the two bit-exact.
//
// Disparity bands. Each pixel searches `lanes` consecutive disparities
// starting at its own band_base (a coarse-to-fine matcher centres the band on
// the coarser level's answer), or at min_disparity everywhere. Disparity d of
// left pixel x is right pixel x - d; a lane is valid when d <= max_disparity
// and 0 <= x - d < width. Invalid lanes cost kInvalidCost (255). Along a path,
// the previous pixel's value at the same absolute disparity is used; where it
// lies outside the previous pixel's band it counts as 255. A path starts at
// the image border as if coming from a pixel with L = 255 everywhere, which
// gives L = C there.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "raven/dense/census.h"
#include "raven/dense/worker_pool.h"

namespace raven::dense {

inline constexpr int kSgmLanes = 16;           // disparities per 128-bit vector of 8-bit costs
inline constexpr uint8_t kInvalidCost = 255;   // cost of a disparity with no right pixel or out of range
inline constexpr int kMaxMatchingCost = 64;    // a census Hamming distance is at most 64
inline constexpr int kMaxP2 = 254 - kMaxMatchingCost;  // keeps L <= 254 on valid lanes

// One level of semi-global matching.
struct SgmProblem {
  int width = 0;   // pixels
  int height = 0;  // pixels
  int min_disparity = 0;   // smallest disparity searched, pixels (may be negative)
  int max_disparity = 15;  // largest disparity searched, pixels (inclusive)
  int lanes = 16;  // disparities per pixel (K), a multiple of kSgmLanes
  // First disparity of each pixel's band, raster order, each in
  // [min_disparity, max_disparity]; nullptr: min_disparity everywhere (then
  // lanes must cover the whole range).
  const int16_t* band_base = nullptr;
  // The left image at this level (CV_8UC1 rows, guide_step bytes apart): P2
  // comes from |I(p) - I(p-r)| through p2_by_gradient.
  const uint8_t* guide = nullptr;
  size_t guide_step = 0;
  int paths = 4;   // 2: left-right and right-left only; 4: and down, up; 8: and the four diagonals
  uint8_t p1 = 7;  // penalty of a one-pixel disparity change
  std::array<uint8_t, 256> p2_by_gradient{};  // penalty of a larger change, by |intensity step|, each <= kMaxP2

  int BandBase(int x, int y) const {
    return band_base ? band_base[static_cast<size_t>(y) * width + x] : min_disparity;
  }
  // Empty when usable, else a message naming the bad field.
  std::string Check() const;
};

// Cost volume, raster order of pixels, `lanes` bytes per pixel:
// cost[(y * width + x) * lanes + k] = C(p, band_base + k).
// Census codes as CensusTransformReference returns them.
void CostVolumeReference(const std::vector<uint64_t>& census_left, const std::vector<uint64_t>& census_right,
                         const SgmProblem& problem, std::vector<uint8_t>& cost);

// The aggregated sum S, laid out like the cost volume, path by path.
void AggregateReference(const std::vector<uint8_t>& cost, const SgmProblem& problem, std::vector<uint16_t>& sum);

// Padding the right image's census planes need for CostVolume lookups.
int RightCensusPadLeft(const SgmProblem& problem);
int RightCensusPadRight(const SgmProblem& problem);

// Receives the aggregated sum S of one row (width * lanes values, valid
// during the call only), on the worker thread that made it. Every row comes
// exactly once; rows of one strip in order.
class SgmRowSink {
 public:
  virtual ~SgmRowSink() = default;
  virtual void Row(int thread, int y, const uint16_t* sum_row) = 0;
};

// The fast kernels: cost volume and aggregation with universal intrinsics,
// split over image strips on a worker pool, so that results are identical
// for any number of threads. Order: the cost volume (row strips); with 4 or 8
// paths the vertical and diagonal sweeps (column strips, the diagonals
// synchronised row by row across strip borders); then the horizontal paths
// (row strips), which complete S one row at a time. Owns its buffers: Run
// allocates only when the geometry grows.
class SgmAggregator {
 public:
  // left: census planes of the left image (not reversed); right: of the right
  // image, reversed, padded with RightCensusPadLeft/Right at least. Without a
  // sink, cost() and sum() hold the whole volumes afterwards; with one, each
  // row of S goes to the sink and is not kept (with 2 paths no volume is made
  // at all: everything happens row by row in cache). Throws
  // std::invalid_argument on a bad problem or mismatched planes.
  void Run(const CensusPlanes& left, const CensusPlanes& right, const SgmProblem& problem, WorkerPool& pool,
           SgmRowSink* sink = nullptr);

  // Valid after a Run without sink: width * height * lanes values each.
  const uint8_t* cost() const { return volumes_valid_ ? cost_.data() : nullptr; }
  const uint16_t* sum() const { return volumes_valid_ ? sum_.data() : nullptr; }
  size_t volume_size() const { return volume_size_; }

 private:
  struct PathRows {  // one path's L (padded slots) and minima (16 equal bytes) for one row
    std::vector<uint8_t> values;
    std::vector<uint8_t> minima;
  };
  // Lane 0 of pixel x's slot, and its minimum (x = -1 and x = width: the
  // border slots, always 255).
  uint8_t* Slot(PathRows& rows, int x) const { return rows.values.data() + (x + 1) * slot_stride_ + slot_pad_; }
  uint8_t* Minimum(PathRows& rows, int x) const { return rows.minima.data() + (x + 1) * 16; }
  void Prepare(const SgmProblem& problem, WorkerPool& pool, bool volumes);
  void CostRows(const CensusPlanes& left, const CensusPlanes& right, const SgmProblem& problem, int thread, int y,
                int rows, uint8_t* const* cost_rows);
  template <int kRows>
  void HorizontalRows(const SgmProblem& problem, int thread, int y, const uint8_t* const* cost_rows,
                      uint16_t* const* sum_rows, bool add_vertical);
  void HorizontalStrip(const CensusPlanes& left, const CensusPlanes& right, const SgmProblem& problem, int thread,
                       int y0, int y1, bool volumes, SgmRowSink* sink);
  void Sweep(const SgmProblem& problem, int strip, int strips, bool down);

  std::vector<uint8_t> cost_;   // cost volume (sweeps, or asked for)
  std::vector<uint16_t> sum_;   // the sweeps' part of S; all of S without a sink
  bool volumes_valid_ = false;
  size_t volume_size_ = 0;
  std::array<uint8_t, 256 * 16> p2_vectors_{};  // P2 by gradient, each in 16 equal bytes
  int width_ = 0, lanes_ = 0, slot_pad_ = 0, slot_stride_ = 0;
  std::vector<PathRows> horizontal_;          // per thread, two rows: left-to-right, right-to-left
  std::vector<std::vector<uint8_t>> codes_;   // per thread: one row of interleaved left census codes
  std::vector<std::vector<uint8_t>> row_cost_;   // per thread: two cost rows (when there is no volume)
  std::vector<std::vector<uint16_t>> row_sum_;   // per thread: two rows of S (with a sink)
  std::vector<PathRows> vertical_;    // [strip][down/up][path 0..2][parity], each strip's columns
  std::unique_ptr<std::atomic<int>[]> progress_;  // [down/up][strip]: rows finished
  int progress_size_ = 0;
};

}  // namespace raven::dense
