#include "raven/dense/hole_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>

#include "raven/dense/disparity_select.h"

namespace raven::dense {
namespace {

constexpr int kFractionScale = 16;  // 4 fraction bits, as OpenCV's matchers
constexpr int16_t kSpeckleUnknown = std::numeric_limits<int16_t>::min();

// Fills the unknown runs of one line of n values spaced step apart.
int FillLine(float* v, uint8_t* st, int n, ptrdiff_t v_step, ptrdiff_t s_step) {
  int filled = 0;
  int i = 0;
  while (i < n) {
    if (std::isfinite(v[i * v_step])) {
      ++i;
      continue;
    }
    const int start = i;
    while (i < n && !std::isfinite(v[i * v_step])) ++i;
    const bool has_left = start > 0, has_right = i < n;
    if (!has_left && !has_right) return 0;  // nothing known on this line
    // Each side's value: the smallest known disparity among the kReach
    // pixels beyond the run (a pixel at an occlusion's edge often matched
    // half foreground; its neighbours a little farther out did not).
    // 3 measured best on Aloe (1: 8.97 %, 2: 8.51, 3: 8.46, 4: 8.48, 6: 8.62).
    constexpr int kReach = 3;
    const auto side = [&](int from, int step) {
      // The adjacent pixel, then further ones while they are known from
      // matching (not unknown, not filled by an earlier run).
      float m = v[from * v_step];
      for (int j = from + step, taken = 1; j >= 0 && j < n && taken < kReach; j += step, ++taken) {
        if (!std::isfinite(v[j * v_step]) || st[j * s_step] == static_cast<uint8_t>(PixelStatus::kFilled)) break;
        m = std::min(m, v[j * v_step]);
      }
      return m;
    };
    float fill = 0;
    if (has_left && has_right)
      fill = std::min(side(start - 1, -1), side(i, 1));
    else
      fill = has_left ? side(start - 1, -1) : side(i, 1);
    for (int j = start; j < i; ++j) {
      v[j * v_step] = fill;
      st[j * s_step] = static_cast<uint8_t>(PixelStatus::kFilled);
    }
    filled += i - start;
  }
  return filled;
}

}  // namespace

int RemoveSpeckles(cv::Mat& disparity, cv::Mat& status, int max_size, double max_diff_px, cv::Mat& fixed_point,
                   cv::Mat& buffer) {
  if (max_size <= 0) return 0;
  fixed_point.create(disparity.size(), CV_16SC1);
  for (int y = 0; y < disparity.rows; ++y) {
    const float* d = disparity.ptr<float>(y);
    int16_t* f = fixed_point.ptr<int16_t>(y);
    for (int x = 0; x < disparity.cols; ++x)
      f[x] = std::isfinite(d[x]) ? static_cast<int16_t>(cvRound(d[x] * kFractionScale)) : kSpeckleUnknown;
  }
  cv::filterSpeckles(fixed_point, kSpeckleUnknown, max_size, max_diff_px * kFractionScale, buffer);
  int removed = 0;
  for (int y = 0; y < disparity.rows; ++y) {
    float* d = disparity.ptr<float>(y);
    const int16_t* f = fixed_point.ptr<int16_t>(y);
    uint8_t* st = status.ptr<uint8_t>(y);
    for (int x = 0; x < disparity.cols; ++x)
      if (f[x] == kSpeckleUnknown && std::isfinite(d[x])) {
        d[x] = kUnknownDisparity;
        st[x] = static_cast<uint8_t>(PixelStatus::kSpeckle);
        ++removed;
      }
  }
  return removed;
}

int32_t SpeckleFilter::Find(int32_t i) const {
  while (parent_[i] != i) i = parent_[i];
  return i;
}

void SpeckleFilter::Union(int32_t a, int32_t b) {
  // Path halving on the way up; the smaller index becomes the root, so the
  // forest's shape does not depend on the order of unions within a strip.
  // Region sizes live at the roots and merge with them.
  while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
  while (parent_[b] != b) b = parent_[b] = parent_[parent_[b]];
  if (a == b) return;
  if (b < a) std::swap(a, b);
  parent_[b] = a;
  size_[a] += size_[b];
}

int SpeckleFilter::Run(cv::Mat& disparity, cv::Mat& status, int max_size, double max_diff_px, WorkerPool& pool) {
  if (max_size <= 0) return 0;
  const int w = disparity.cols, h = disparity.rows, threads = pool.size();
  const size_t n = static_cast<size_t>(w) * h;
  parent_.resize(n);
  size_.resize(n);
  run_.resize(n);
  rows_.resize(threads);
  for (std::vector<int>& r : rows_) r.resize(2 * static_cast<size_t>(w));
  removed_.assign(threads, 0);
  // Disparities in 1/16 px, as cv::filterSpeckles sees OpenCV's fixed-point
  // maps; kNone for unknown pixels.
  constexpr int kNone = std::numeric_limits<int>::min();
  const int max_diff = cvRound(max_diff_px * kFractionScale);
  const auto fixed_row = [&](int y, int* q) {
    const float* d = disparity.ptr<float>(y);
    for (int x = 0; x < w; ++x) q[x] = std::isfinite(d[x]) ? cvRound(d[x] * kFractionScale) : kNone;
  };
  const auto close = [&](int a, int b) { return a != kNone && b != kNone && std::abs(a - b) <= max_diff; };
  const auto strip = [&](int t) {
    return std::pair<int, int>(static_cast<int>(static_cast<long>(t) * h / threads),
                               static_cast<int>(static_cast<long>(t + 1) * h / threads));
  };
  // Unions of the runs of row y with those of row y - 1 that touch them;
  // consecutive pixels mostly meet the same pair of runs, which is joined once.
  const auto join_rows = [&](int y, const int* q, const int* up) {
    const int32_t* run = run_.data() + static_cast<size_t>(y) * w;
    const int32_t* run_up = run - w;
    int32_t last = -1, last_up = -1;
    for (int x = 0; x < w; ++x) {
      if (!close(q[x], up[x])) continue;
      if (run[x] == last && run_up[x] == last_up) continue;
      last = run[x];
      last_up = run_up[x];
      Union(last, last_up);
    }
  };
  // Label each strip by runs: a run is a stretch of a row whose neighbours
  // differ by at most max_diff, named after its first pixel's index.
  pool.Run([&](int t) {
    const auto [y0, y1] = strip(t);
    int* up = rows_[t].data();
    int* q = up + w;
    for (int y = y0; y < y1; ++y) {
      fixed_row(y, q);
      const int32_t row0 = static_cast<int32_t>(static_cast<size_t>(y) * w);
      int32_t* run = run_.data() + row0;
      for (int x = 0; x < w;) {
        if (q[x] == kNone) {
          run[x++] = -1;
          continue;
        }
        const int start = x;
        const int32_t id = row0 + start;
        run[x++] = id;
        while (x < w && close(q[x], q[x - 1])) run[x++] = id;
        parent_[id] = id;
        size_[id] = x - start;
      }
      if (y > y0) join_rows(y, q, up);
      std::swap(up, q);
    }
  });
  // Join the strips along their borders (one row pair per border).
  for (int t = 1; t < threads; ++t) {
    const int y = strip(t).first;
    if (y <= 0 || y >= h) continue;
    int* up = rows_[0].data();
    int* q = up + w;
    fixed_row(y - 1, up);
    fixed_row(y, q);
    join_rows(y, q, up);
  }
  // Reject the runs of small regions (read-only finds: the forest is done).
  pool.Run([&](int t) {
    const auto [y0, y1] = strip(t);
    int removed_here = 0;  // local: the threads' counters share a cache line
    for (int y = y0; y < y1; ++y) {
      float* d = disparity.ptr<float>(y);
      uint8_t* st = status.ptr<uint8_t>(y);
      const int32_t* run = run_.data() + static_cast<size_t>(y) * w;
      for (int x = 0; x < w;) {
        const int32_t id = run[x];
        if (id < 0) {
          ++x;
          continue;
        }
        const bool small = size_[Find(id)] <= max_size;
        for (; x < w && run[x] == id; ++x)
          if (small) {
            d[x] = kUnknownDisparity;
            st[x] = static_cast<uint8_t>(PixelStatus::kSpeckle);
            ++removed_here;
          }
      }
    }
    removed_[t] = removed_here;
  });
  int removed = 0;
  for (int r : removed_) removed += r;
  return removed;
}

int FillHoleRows(cv::Mat& disparity, cv::Mat& status, int y0, int y1) {
  int filled = 0;
  for (int y = y0; y < y1; ++y)
    filled += FillLine(disparity.ptr<float>(y), status.ptr<uint8_t>(y), disparity.cols, 1, 1);
  return filled;
}

int FillHoleColumns(cv::Mat& disparity, cv::Mat& status) {
  // Only rows without any known pixel are left after the row pass; most
  // images have none, and then this is one look at each row's first pixel.
  bool any = false;
  for (int y = 0; y < disparity.rows && !any; ++y) any = !std::isfinite(disparity.at<float>(y, 0));
  if (!any) return 0;
  int filled = 0;
  const ptrdiff_t v_row = static_cast<ptrdiff_t>(disparity.step1());
  const ptrdiff_t s_row = static_cast<ptrdiff_t>(status.step1());
  for (int x = 0; x < disparity.cols; ++x)
    filled += FillLine(disparity.ptr<float>(0) + x, status.ptr<uint8_t>(0) + x, disparity.rows, v_row, s_row);
  return filled;
}

int FillHolesBackground(cv::Mat& disparity, cv::Mat& status) {
  return FillHoleRows(disparity, status, 0, disparity.rows) + FillHoleColumns(disparity, status);
}

}  // namespace raven::dense
