#include "raven/dense/dense_matcher.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <cstdlib>

#include <opencv2/imgproc.hpp>

#include "raven/dense/disparity_select.h"
#include "raven/dense/hole_fill.h"
#include "raven/dense/pyramid.h"

namespace raven::dense {
namespace {

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

int FloorHalf(int v) { return v >= 0 ? v / 2 : -((-v + 1) / 2); }
int RoundUp16(int v) { return (v + 15) / 16 * 16; }

// Rows [begin, end) of n split into `parts` nearly equal strips.
int StripStart(int n, int part, int parts) { return static_cast<int>(static_cast<long>(n) * part / parts); }

}  // namespace

struct DenseMatcher::Level {
  int width = 0, height = 0;
  int min_disparity = 0, max_disparity = 0;
  int census_width = 9, census_height = 7;  // census window at this level
  cv::Mat gray_left, gray_right;      // CV_8UC1 at this level
  cv::Mat padded_left, padded_right;  // census sources (census.h)
  CensusPlanes census_left, census_right;
  cv::Mat band;  // CV_16SC1 first disparity of every pixel's band (finer levels)
  SgmProblem problem;
  SgmAggregator aggregator;
  cv::Mat disparity, winner, status, right_winner;
};

DenseMatcher::DenseMatcher(const DenseOptions& options) : options_(options), pool_(std::max(1, options.threads)) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("dense options: " + e);
}

DenseMatcher::~DenseMatcher() = default;

int DenseMatcher::LevelsFor(int width, int height) const {
  int coarse = 0;
  int lo = options_.min_disparity, hi = options_.max_disparity;
  const auto can_halve = [&](int n) { return (width >> (n + 1)) >= 16 && (height >> (n + 1)) >= 8; };
  if (options_.pyramid_levels >= 0) {
    while (coarse < options_.pyramid_levels && can_halve(coarse)) ++coarse;
  } else {
    // Enough levels to bring the coarsest search down to 64 disparities.
    while (hi - lo > 64 && can_halve(coarse)) {
      lo = FloorHalf(lo);
      hi = FloorHalf(hi);
      ++coarse;
    }
  }
  // A range that fits one band needs no coarse level.
  if (options_.max_disparity - options_.min_disparity + 1 <= options_.band_px) coarse = 0;
  return coarse + 1;
}

void DenseMatcher::PrepareLevels(cv::Size size) {
  if (size == prepared_size_) return;
  const int n = LevelsFor(size.width, size.height);
  levels_.clear();
  int w = size.width, h = size.height, lo = options_.min_disparity, hi = options_.max_disparity;
  std::array<uint8_t, 256> p2_lut{};
  for (int g = 0; g < 256; ++g) {
    const int s = options_.p2_gradient_scale;
    p2_lut[g] = static_cast<uint8_t>(s > 0 ? std::max(options_.p1, options_.p2 * s / (s + g)) : options_.p2);
  }
  for (int i = 0; i < n; ++i) {
    auto level = std::make_unique<Level>();
    Level& l = *level;
    l.width = w;
    l.height = h;
    l.min_disparity = lo;
    l.max_disparity = hi;
    const bool coarsest = i == n - 1;
    l.census_width = options_.census_width;
    l.census_height = options_.census_height;
    const int bits = CensusBits(l.census_width, l.census_height);
    l.gray_left.create(h, w, CV_8UC1);
    l.gray_right.create(h, w, CV_8UC1);
    const cv::Size padded = CensusPaddedSize({w, h}, l.census_width, l.census_height);
    l.padded_left.create(padded, CV_8UC1);
    l.padded_right.create(padded, CV_8UC1);
    SgmProblem& p = l.problem;
    p.width = w;
    p.height = h;
    p.min_disparity = lo;
    p.max_disparity = hi;
    if (coarsest) {
      p.lanes = RoundUp16(hi - lo + 1);
      p.band_base = nullptr;
    } else {
      p.lanes = options_.band_px;
      l.band.create(h, w, CV_16SC1);
      p.band_base = l.band.ptr<int16_t>(0);
    }
    p.guide = l.gray_left.ptr<uint8_t>(0);
    p.guide_step = l.gray_left.step[0];
    p.paths = options_.paths;
    if (!coarsest) p.paths = options_.band_paths;
    p.p1 = static_cast<uint8_t>(options_.p1);
    p.p2_by_gradient = p2_lut;
    PrepareCensusPlanes(w, h, bits, 16, 16, /*reversed=*/false, l.census_left);
    PrepareCensusPlanes(w, h, bits, RightCensusPadLeft(p), RightCensusPadRight(p), /*reversed=*/true,
                        l.census_right);
    l.disparity.create(h, w, CV_32FC1);
    l.winner.create(h, w, CV_16SC1);
    l.status.create(h, w, CV_8UC1);
    l.right_winner.create(h, w, CV_16SC1);
    levels_.push_back(std::move(level));
    w = (w + 1) / 2;
    h = (h + 1) / 2;
    // Halving the range rounds the maximum down: the finer band reaches 8
    // disparities beyond twice the coarse answer, so the half pixel lost
    // does not matter, and [0, 127] becomes [0, 63]: 64 lanes, not 80.
    lo = FloorHalf(lo);
    hi = FloorHalf(hi);
  }
  right_scratch_.resize(pool_.size());
  prepared_size_ = size;
}

void DenseMatcher::MakeBands(int index) {
  Level& fine = *levels_[index];
  const Level& coarse = *levels_[index + 1];
  const int w = fine.width, h = fine.height, wc = coarse.width, hc = coarse.height;
  const int lanes = fine.problem.lanes;
  const int lo = fine.min_disparity, hi_base = std::max(lo, fine.max_disparity - lanes + 1);
  // The coarse pixel (x / 2, y / 2) covers fine pixels 2x, 2x + 1 (pyramid.h),
  // and its disparity is half the fine one.
  pool_.Run([&](int t) {
    const int y0 = StripStart(h, t, pool_.size()), y1 = StripStart(h, t + 1, pool_.size());
    for (int y = y0; y < y1; ++y) {
      const float* dc = coarse.disparity.ptr<float>(std::min(hc - 1, y / 2));
      int16_t* band = fine.band.ptr<int16_t>(y);
      for (int x = 0; x < w; ++x) {
        const float d = dc[std::min(wc - 1, x / 2)];
        int b = lo;
        if (std::isfinite(d)) b = cvRound(2.0f * d) - lanes / 2;
        band[x] = static_cast<int16_t>(std::clamp(b, lo, hi_base));
      }
    }
  });
}

void DenseMatcher::RunLevel(int index, bool finest, DenseStats& stats) {
  Level& l = *levels_[index];
  const int threads = pool_.size();
  Clock::time_point t = Clock::now();
  const int padded_rows = l.padded_left.rows;
  pool_.Run([&](int i) {
    const int r0 = StripStart(padded_rows, i, threads), r1 = StripStart(padded_rows, i + 1, threads);
    PadForCensus(l.gray_left, l.census_width, l.census_height, r0, r1, l.padded_left);
    PadForCensus(l.gray_right, l.census_width, l.census_height, r0, r1, l.padded_right);
  });
  pool_.Run([&](int i) {
    const int y0 = StripStart(l.height, i, threads), y1 = StripStart(l.height, i + 1, threads);
    CensusTransformRows(l.padded_left, l.census_width, l.census_height, y0, y1, l.census_left);
    CensusTransformRows(l.padded_right, l.census_width, l.census_height, y0, y1, l.census_right);
  });
  stats.census_ms += MsSince(t);

  t = Clock::now();
  // Coarse levels only centre the finer bands: plain winners, no checks.
  // Rejecting there (and filling with background) measured worse on Aloe
  // than letting the full-size checks judge (bad-1.0 9.0 % with the
  // left-right check on the coarse level, 8.8 % without).
  // Winners are picked row by row as the aggregator completes S, while the
  // row is still in cache (no sum volume is written).
  struct Sink : SgmRowSink {
    Level* level = nullptr;
    SelectParams select;
    bool lr = false;
    int tolerance = 0;
    std::vector<std::vector<int16_t>>* scratch = nullptr;
    std::vector<std::array<int, 8>>* counts = nullptr;  // per thread, by PixelStatus
    void Row(int thread, int y, const uint16_t* sum_row) override {
      Level& l = *level;
      SelectRow(sum_row, l.problem, select, y, l.disparity, l.winner, l.status, lr ? &l.right_winner : nullptr,
                (*scratch)[thread]);
      if (lr) LeftRightCheckRows(l.winner, l.right_winner, tolerance, y, y + 1, l.disparity, l.status);
      // Counted in a local array, added once per row: the threads' arrays
      // share a cache line, and a per-pixel increment there made the two
      // cores pass it back and forth (false sharing).
      std::array<int, 8> row_count{};
      const uint8_t* st = l.status.ptr<uint8_t>(y);
      for (int x = 0; x < l.width; ++x) ++row_count[st[x] & 7];
      std::array<int, 8>& count = (*counts)[thread];
      for (int i = 0; i < 8; ++i) count[i] += row_count[i];
    }
  } sink;
  status_counts_.assign(threads, std::array<int, 8>{});
  sink.counts = &status_counts_;
  sink.level = &l;
  sink.select.subpixel = options_.subpixel;
  sink.select.uniqueness_percent = finest ? options_.uniqueness_percent : 0;
  sink.lr = finest && options_.lr_tolerance_px >= 0;
  sink.tolerance = options_.lr_tolerance_px;
  sink.scratch = &right_scratch_;
  l.aggregator.Run(l.census_left, l.census_right, l.problem, pool_, &sink);
  stats.match_ms += MsSince(t);

  t = Clock::now();
  if (finest) {
    std::array<int, 8> count{};
    for (const std::array<int, 8>& c : status_counts_)
      for (int i = 0; i < 8; ++i) count[i] += c[i];
    const auto n = [&](PixelStatus s) { return count[static_cast<int>(s)]; };
    // Speckle removal only turns valid pixels into speckles.
    stats.speckle =
        speckles_.Run(l.disparity, l.status, options_.speckle_size_px, options_.speckle_range_px, pool_);
    stats.valid = n(PixelStatus::kValid) - stats.speckle;
    stats.no_candidate = n(PixelStatus::kNoCandidate);
    stats.band_edge = n(PixelStatus::kBandEdge);
    stats.not_unique = n(PixelStatus::kNotUnique);
    stats.occluded = n(PixelStatus::kOccluded);
    stats.mismatch = n(PixelStatus::kMismatch);
  }
  // Coarse levels are always filled: every finer pixel needs a band centre.
  if (!finest || options_.hole_fill == HoleFill::kBackground) {
    fill_counts_.assign(threads, 0);
    pool_.Run([&](int i) {
      fill_counts_[i] = FillHoleRows(l.disparity, l.status, StripStart(l.height, i, threads),
                                     StripStart(l.height, i + 1, threads));
    });
    int filled = FillHoleColumns(l.disparity, l.status);
    for (int c : fill_counts_) filled += c;
    if (finest) stats.filled = filled;
  }
  stats.post_ms += MsSince(t);
}

void DenseMatcher::Compute(const cv::Mat& left, const cv::Mat& right, DenseResult& result) {
  const Clock::time_point start = Clock::now();
  if (left.empty() || right.empty()) throw std::invalid_argument("DenseMatcher: empty image");
  if (left.size() != right.size())
    throw std::invalid_argument("DenseMatcher: left image is " + std::to_string(left.cols) + "x" +
                                std::to_string(left.rows) + ", right image " + std::to_string(right.cols) + "x" +
                                std::to_string(right.rows) + "; they must be the same size");
  if (left.type() != right.type() || (left.type() != CV_8UC1 && left.type() != CV_8UC3))
    throw std::invalid_argument("DenseMatcher: images must both be CV_8UC1 or both CV_8UC3 (BGR)");
  PrepareLevels(left.size());
  Level& full = *levels_[0];
  // The full-size level writes straight into the result's matrices (made
  // once, reused while their size fits): no copy at the end.
  result.disparity_px.create(left.size(), CV_32FC1);
  result.status.create(left.size(), CV_8UC1);
  full.disparity = result.disparity_px;
  full.status = result.status;
  // Gray conversion in row strips: each strip converts into its rows of the
  // (already sized) gray images, so nothing is allocated.
  const int threads = pool_.size();
  pool_.Run([&](int i) {
    const cv::Range rows(StripStart(left.rows, i, threads), StripStart(left.rows, i + 1, threads));
    if (rows.empty()) return;
    cv::Mat gl = full.gray_left.rowRange(rows), gr = full.gray_right.rowRange(rows);
    if (left.type() == CV_8UC3) {
      cv::cvtColor(left.rowRange(rows), gl, cv::COLOR_BGR2GRAY);
      cv::cvtColor(right.rowRange(rows), gr, cv::COLOR_BGR2GRAY);
    } else {
      left.rowRange(rows).copyTo(gl);
      right.rowRange(rows).copyTo(gr);
    }
  });
  DenseStats stats;
  stats.width = left.cols;
  stats.height = left.rows;
  stats.levels = static_cast<int>(levels_.size());
  const Clock::time_point t = Clock::now();
  for (size_t i = 1; i < levels_.size(); ++i) {
    const Level& fine = *levels_[i - 1];
    Level& l = *levels_[i];
    pool_.Run([&](int s) {
      const int y0 = StripStart(l.height, s, threads), y1 = StripStart(l.height, s + 1, threads);
      HalveImageRows(fine.gray_left, l.gray_left, y0, y1);
      HalveImageRows(fine.gray_right, l.gray_right, y0, y1);
    });
  }
  stats.census_ms += MsSince(t);
  stats.coarse_width = levels_.back()->width;
  stats.coarse_height = levels_.back()->height;
  for (int i = static_cast<int>(levels_.size()) - 1; i >= 0; --i) {
    if (i + 1 < static_cast<int>(levels_.size())) {
      const Clock::time_point tb = Clock::now();
      MakeBands(i);
      stats.post_ms += MsSince(tb);
    }
    RunLevel(i, i == 0, stats);
  }
  stats.total_ms = MsSince(start);
  result.stats = stats;
}

DenseResult DenseMatcher::Compute(const cv::Mat& left, const cv::Mat& right) {
  DenseResult result;
  Compute(left, right, result);
  return result;
}

}  // namespace raven::dense
