#include "raven/stopgo/clustering.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace raven::stopgo {
namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

void Unite(std::vector<int>& parent, int a, int b) {
  a = Find(parent, a);
  b = Find(parent, b);
  if (a == b) return;
  // The smaller index becomes the root: groups are then numbered in order
  // of their first cell, deterministically.
  if (a < b) parent[b] = a; else parent[a] = b;
}

// Counting sort of the indices [begin, end) of `order` by key(index) in
// [0, keys): stable. `start` gets keys + 1 offsets; scratch is reused.
template <typename Key>
void SortByKey(std::vector<int>& order, int begin, int end, int keys, Key key, std::vector<int>& start,
               std::vector<int>& scratch) {
  start.assign(static_cast<size_t>(keys) + 1, 0);
  for (int k = begin; k < end; ++k) ++start[static_cast<size_t>(key(order[k])) + 1];
  for (int k = 1; k <= keys; ++k) start[k] += start[k - 1];
  scratch.resize(static_cast<size_t>(end - begin));
  for (int k = begin; k < end; ++k) scratch[static_cast<size_t>(start[key(order[k])]++)] = order[k];
  // start[k] now holds the end of key k; shift back to the beginnings.
  for (int k = keys; k > 0; --k) start[k] = start[k - 1];
  start[0] = 0;
  std::copy(scratch.begin(), scratch.end(), order.begin() + begin);
}

}  // namespace

std::string ClusteringOptions::Check() const {
  if (!(disparity_bin_px > 0) || !std::isfinite(disparity_bin_px)) return "disparity_bin_px: must be > 0";
  if (min_features < 1) return "min_features: must be >= 1, got " + std::to_string(min_features);
  if (!(link_gap_m > 0) || !std::isfinite(link_gap_m)) return "link_gap_m: must be > 0";
  if (min_link_gap_px < 1) return "min_link_gap_px: must be >= 1, got " + std::to_string(min_link_gap_px);
  if (!(min_row_span_fraction >= 0 && min_row_span_fraction <= 1))
    return "min_row_span_fraction: must be in [0, 1]";
  return {};
}

ClusteringOptions ClusteringOptions::ForImageWidth(int width) {
  ClusteringOptions o;
  if (width < 320) {
    o.min_features = 4;
    o.min_link_gap_px = 1;
  }
  return o;
}

int SegmentPeaks(const std::vector<int>& counts, std::vector<int>& peak_of_bin) {
  const int n = static_cast<int>(counts.size());
  peak_of_bin.assign(static_cast<size_t>(n), -1);
  int peaks = 0;
  bool in_run = false, descending = false;
  for (int b = 0; b < n; ++b) {
    if (counts[b] <= 0) {
      in_run = false;
      continue;
    }
    if (!in_run) {
      // A new run of non-empty bins starts a new peak.
      ++peaks;
      in_run = true;
      descending = false;
    } else if (counts[b] > counts[b - 1]) {
      // Rising again after a fall: the bin before was a valley; this climbs
      // a new peak.
      if (descending) {
        ++peaks;
        descending = false;
      }
    } else if (counts[b] < counts[b - 1]) {
      descending = true;
    }
    peak_of_bin[b] = peaks - 1;
  }
  return peaks;
}

ClusteringResult ClusterByRange(const std::vector<FeaturePoint>& points, cv::Size image_size,
                                double baseline_m, const ClusteringOptions& options,
                                std::vector<RangeObject>& objects, ClusteringWorkspace& ws) {
  if (const std::string e = options.Check(); !e.empty()) throw std::invalid_argument("ClusterByRange: " + e);
  if (!(baseline_m > 0)) throw std::invalid_argument("ClusterByRange: baseline_m must be > 0");
  if (image_size.width <= 0 || image_size.height <= 0)
    throw std::invalid_argument("ClusterByRange: empty image size");
  objects.clear();
  ClusteringResult result;
  if (points.empty()) return result;

  // --- The z-histogram, bins uniform in disparity ---
  int d_min = std::numeric_limits<int>::max(), d_max = std::numeric_limits<int>::min();
  for (const FeaturePoint& p : points) {
    if (p.column < 0 || p.column >= image_size.width || p.row < 0 || p.row >= image_size.height)
      throw std::invalid_argument("ClusterByRange: point (" + std::to_string(p.column) + ", " +
                                  std::to_string(p.row) + ") outside the image");
    d_min = std::min<int>(d_min, p.disparity_px);
    d_max = std::max<int>(d_max, p.disparity_px);
  }
  const double bin_px = options.disparity_bin_px;
  const int bins = static_cast<int>(std::floor((d_max - d_min) / bin_px)) + 1;
  auto bin_of = [&](const FeaturePoint& p) {
    return std::min(bins - 1, static_cast<int>(std::floor((p.disparity_px - d_min) / bin_px)));
  };
  ws.counts.assign(static_cast<size_t>(bins), 0);
  for (const FeaturePoint& p : points) ++ws.counts[static_cast<size_t>(bin_of(p))];
  result.bins = bins;
  const int peaks = SegmentPeaks(ws.counts, ws.peak_of_bin);
  result.peaks = peaks;

  // Points ordered by peak (counting sort; stable, so within a peak they
  // stay in input order).
  ws.order.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) ws.order[i] = static_cast<int>(i);
  SortByKey(ws.order, 0, static_cast<int>(points.size()), peaks,
            [&](int i) { return ws.peak_of_bin[static_cast<size_t>(bin_of(points[static_cast<size_t>(i)]))]; },
            ws.peak_start, ws.scratch);

  // Grid labels sized for the finest grid (allocated once per resolution).
  const int g_min = options.min_link_gap_px;
  const size_t max_cells = static_cast<size_t>((image_size.width + g_min - 1) / g_min) *
                           static_cast<size_t>((image_size.height + g_min - 1) / g_min);
  if (ws.cell_label.size() != max_cells) {
    ws.cell_label.assign(max_cells, -1);
    ws.previous_label.assign(max_cells, -1);
  }
  if (ws.row_min.size() != static_cast<size_t>(image_size.height)) {
    ws.row_min.assign(static_cast<size_t>(image_size.height), std::numeric_limits<int>::max());
    ws.row_max.assign(static_cast<size_t>(image_size.height), std::numeric_limits<int>::min());
  }

  for (int peak = 0; peak < peaks; ++peak) {
    const int begin = ws.peak_start[static_cast<size_t>(peak)];
    const int end = ws.peak_start[static_cast<size_t>(peak) + 1];
    const int size = end - begin;
    if (size < options.min_features) {
      result.features_dropped += size;
      continue;
    }
    auto peak_point = [&](int position) -> const FeaturePoint& {
      return points[static_cast<size_t>(ws.order[static_cast<size_t>(begin + position)])];
    };
    // --- Image-plane groups of this peak ---
    int groups = 1;
    ws.point_group.assign(static_cast<size_t>(size), 0);
    if (options.split_image_plane) {
      double sum_d = 0;
      int b_lo = bins, b_hi = -1;
      for (int k = 0; k < size; ++k) {
        sum_d += peak_point(k).disparity_px;
        b_lo = std::min(b_lo, bin_of(peak_point(k)));
        b_hi = std::max(b_hi, bin_of(peak_point(k)));
      }
      const double mean_d = sum_d / size;
      // The link gap in pixels at this range: gap_m * f / z = gap_m * d / s.
      const int g = std::max(g_min, static_cast<int>(std::lround(options.link_gap_m * mean_d / baseline_m)));
      const int gw = (image_size.width + g - 1) / g, gh = (image_size.height + g - 1) / g;
      // Bin by bin (positions sorted by bin), linking each cell to its 8
      // neighbours in the same bin and the 9 cells around it in the bin
      // before: 26-connectivity in (cell x, cell y, disparity bin).
      ws.positions.resize(static_cast<size_t>(size));
      for (int k = 0; k < size; ++k) ws.positions[static_cast<size_t>(k)] = k;
      SortByKey(ws.positions, 0, size, b_hi - b_lo + 1,
                [&](int k) { return bin_of(peak_point(k)) - b_lo; }, ws.group_start, ws.scratch);
      ws.cells.clear();
      ws.parent.clear();
      size_t previous_begin = 0, previous_end = 0;  // compact cells of the bin before
      for (int bb = 0; bb <= b_hi - b_lo; ++bb) {
        const size_t current_begin = ws.cells.size();
        for (int k = ws.group_start[static_cast<size_t>(bb)]; k < ws.group_start[static_cast<size_t>(bb) + 1]; ++k) {
          const int position = ws.positions[static_cast<size_t>(k)];
          const FeaturePoint& p = peak_point(position);
          const int cell = (p.row / g) * gw + p.column / g;
          int& label = ws.cell_label[static_cast<size_t>(cell)];
          if (label < 0) {
            label = static_cast<int>(ws.cells.size());
            ws.cells.push_back(cell);
            ws.parent.push_back(label);
          }
          ws.point_group[static_cast<size_t>(position)] = label;  // compact cell for now
        }
        static constexpr int kDx[4] = {-1, -1, 0, 1}, kDy[4] = {0, -1, -1, -1};
        for (size_t c = current_begin; c < ws.cells.size(); ++c) {
          const int cx = ws.cells[c] % gw, cy = ws.cells[c] / gw;
          for (int n = 0; n < 4; ++n) {  // same bin: the four earlier 8-neighbours
            const int nx = cx + kDx[n], ny = cy + kDy[n];
            if (nx < 0 || nx >= gw || ny < 0 || ny >= gh) continue;
            const int other = ws.cell_label[static_cast<size_t>(ny * gw + nx)];
            if (other >= 0) Unite(ws.parent, static_cast<int>(c), other);
          }
          if (previous_end == previous_begin) continue;
          for (int ny = std::max(0, cy - 1); ny <= std::min(gh - 1, cy + 1); ++ny) {  // bin before
            for (int nx = std::max(0, cx - 1); nx <= std::min(gw - 1, cx + 1); ++nx) {
              const int other = ws.previous_label[static_cast<size_t>(ny * gw + nx)];
              if (other >= 0) Unite(ws.parent, static_cast<int>(c), other);
            }
          }
        }
        for (size_t c = previous_begin; c < previous_end; ++c) ws.previous_label[static_cast<size_t>(ws.cells[c])] = -1;
        std::swap(ws.cell_label, ws.previous_label);
        previous_begin = current_begin;
        previous_end = ws.cells.size();
      }
      for (size_t c = previous_begin; c < previous_end; ++c) ws.previous_label[static_cast<size_t>(ws.cells[c])] = -1;
      // Group numbers: roots in order of their first cell.
      ws.group_of_cell.assign(ws.cells.size(), -1);
      groups = 0;
      for (size_t c = 0; c < ws.cells.size(); ++c)
        if (Find(ws.parent, static_cast<int>(c)) == static_cast<int>(c)) ws.group_of_cell[c] = groups++;
      for (size_t c = 0; c < ws.cells.size(); ++c) {
        ws.group_of_cell[c] = ws.group_of_cell[static_cast<size_t>(Find(ws.parent, static_cast<int>(c)))];
      }
      for (int& gp : ws.point_group) gp = ws.group_of_cell[static_cast<size_t>(gp)];
    }
    // This peak's positions ordered by group.
    ws.positions.resize(static_cast<size_t>(size));
    for (int k = 0; k < size; ++k) ws.positions[static_cast<size_t>(k)] = k;
    SortByKey(ws.positions, 0, size, groups, [&](int k) { return ws.point_group[static_cast<size_t>(k)]; },
              ws.group_start, ws.scratch);
    for (int grp = 0; grp < groups; ++grp) {
      const int gb = ws.group_start[static_cast<size_t>(grp)];
      const int ge = ws.group_start[static_cast<size_t>(grp) + 1];
      if (ge - gb < options.min_features) {
        result.features_dropped += ge - gb;
        continue;
      }
      auto point_at = [&](int k) -> const FeaturePoint& {
        return peak_point(ws.positions[static_cast<size_t>(k)]);
      };
      // Column span of every row of the group, for thin-row trimming.
      int top = image_size.height, bottom = -1;
      for (int k = gb; k < ge; ++k) {
        const FeaturePoint& p = point_at(k);
        ws.row_min[p.row] = std::min<int>(ws.row_min[p.row], p.column);
        ws.row_max[p.row] = std::max<int>(ws.row_max[p.row], p.column);
        top = std::min<int>(top, p.row);
        bottom = std::max<int>(bottom, p.row);
      }
      auto span = [&](int r) { return ws.row_max[r] >= ws.row_min[r] ? ws.row_max[r] - ws.row_min[r] + 1 : 0; };
      int widest = 0;
      for (int r = top; r <= bottom; ++r) widest = std::max(widest, span(r));
      const double need = options.min_row_span_fraction * widest;
      int keep_top = top, keep_bottom = bottom;
      if (need > 0) {
        while (keep_top < keep_bottom && span(keep_top) < need) ++keep_top;
        while (keep_bottom > keep_top && span(keep_bottom) < need) --keep_bottom;
      }
      for (int r = top; r <= bottom; ++r) {
        ws.row_min[r] = std::numeric_limits<int>::max();
        ws.row_max[r] = std::numeric_limits<int>::min();
      }
      // The object from the kept rows.
      int min_col = image_size.width, max_col = -1, n = 0;
      double sum_d = 0;
      Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();
      for (int k = gb; k < ge; ++k) {
        const FeaturePoint& p = point_at(k);
        if (p.row < keep_top || p.row > keep_bottom) continue;
        min_col = std::min<int>(min_col, p.column);
        max_col = std::max<int>(max_col, p.column);
        sum_d += p.disparity_px;
        sum_p += Eigen::Vector3d(p.x_m, p.y_m, p.z_m);
        ++n;
      }
      if (n < options.min_features) {
        result.features_dropped += ge - gb;
        continue;
      }
      result.features_dropped += (ge - gb) - n;
      RangeObject o;
      o.peak = peak;
      o.rect = cv::Rect(min_col, keep_top, max_col - min_col + 1, keep_bottom - keep_top + 1);
      o.features = n;
      o.mean_disparity_px = sum_d / n;
      o.mean_point_m = sum_p / n;
      result.features_used += n;
      objects.push_back(o);
    }
  }
  result.objects = static_cast<int>(objects.size());
  return result;
}

}  // namespace raven::stopgo
