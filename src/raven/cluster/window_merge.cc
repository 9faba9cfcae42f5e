#include "raven/cluster/window_merge.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace raven {
namespace {

// Row-major order of the top-left corner, then size: deterministic output.
bool RowMajorLess(const ZoomWindow& a, const ZoomWindow& b) {
  if (a.rect.y != b.rect.y) return a.rect.y < b.rect.y;
  if (a.rect.x != b.rect.x) return a.rect.x < b.rect.x;
  if (a.rect.width != b.rect.width) return a.rect.width < b.rect.width;
  return a.rect.height < b.rect.height;
}

// Two windows -> one: the bounding rect; provenance from the richer one.
void Absorb(ZoomWindow& into, const ZoomWindow& other) {
  into.rect |= other.rect;
  into.merged += other.merged;
  if (other.feature_count > into.feature_count) {
    into.feature_count = other.feature_count;
    into.edge_density = other.edge_density;
    into.grid = other.grid;
    into.bin = other.bin;
  }
}

void RemoveDuplicates(std::vector<ZoomWindow>& windows, MergeStats& stats) {
  std::sort(windows.begin(), windows.end(), RowMajorLess);
  size_t kept = 0;
  for (size_t i = 0; i < windows.size(); ++i) {
    if (kept > 0 && windows[kept - 1].rect == windows[i].rect) {
      Absorb(windows[kept - 1], windows[i]);  // same rect: only provenance
      ++stats.duplicates_removed;
      continue;
    }
    if (kept != i) windows[kept] = windows[i];
    ++kept;
  }
  windows.resize(kept);
}

// Thesis 3.5. Each pass compares every pair; a union restarts the scan of
// the grown window's partners. Ends because every union removes a window.
void UnionOverlapping(std::vector<ZoomWindow>& windows, MergeStats& stats) {
  bool changed = true;
  while (changed) {
    changed = false;
    for (size_t i = 0; i < windows.size(); ++i) {
      for (size_t j = i + 1; j < windows.size();) {
        if (RectsOverlap(windows[i].rect, windows[j].rect)) {
          Absorb(windows[i], windows[j]);
          windows[j] = windows.back();
          windows.pop_back();
          ++stats.unions_made;
          changed = true;
          j = i + 1;  // windows[i] grew: partners already passed may overlap now
        } else {
          ++j;
        }
      }
    }
  }
}

// Thesis 4.5.1, greedy by decreasing area (ties: more features, then
// row-major) so the result does not depend on the input order.
void KeepLargest(std::vector<ZoomWindow>& windows, MergeStats& stats) {
  std::sort(windows.begin(), windows.end(), [](const ZoomWindow& a, const ZoomWindow& b) {
    if (a.rect.area() != b.rect.area()) return a.rect.area() > b.rect.area();
    if (a.feature_count != b.feature_count) return a.feature_count > b.feature_count;
    return RowMajorLess(a, b);
  });
  size_t kept = 0;
  for (size_t i = 0; i < windows.size(); ++i) {
    bool dropped = false;
    for (size_t k = 0; k < kept; ++k) {
      if (RectsOverlap(windows[k].rect, windows[i].rect)) {
        windows[k].merged += windows[i].merged;
        ++stats.dropped_overlapping;
        dropped = true;
        break;  // counted to the largest kept window it overlaps
      }
    }
    if (dropped) continue;
    if (kept != i) windows[kept] = windows[i];
    ++kept;
  }
  windows.resize(kept);
}

}  // namespace

const char* OverlapMergeName(OverlapMerge mode) {
  switch (mode) {
    case OverlapMerge::kUnion:
      return "union";
    case OverlapMerge::kKeepLargest:
      return "keep-largest";
    case OverlapMerge::kNone:
      return "none";
  }
  return "unknown";
}

void MergeOverlappingWindows(OverlapMerge mode, std::vector<ZoomWindow>& windows,
                             MergeStats& stats) {
  if (mode != OverlapMerge::kUnion && mode != OverlapMerge::kKeepLargest &&
      mode != OverlapMerge::kNone)
    throw std::invalid_argument("MergeOverlappingWindows: unknown OverlapMerge value " +
                                std::to_string(static_cast<int>(mode)));
  RemoveDuplicates(windows, stats);
  if (mode == OverlapMerge::kUnion) UnionOverlapping(windows, stats);
  if (mode == OverlapMerge::kKeepLargest) KeepLargest(windows, stats);
  std::sort(windows.begin(), windows.end(), RowMajorLess);
}

int RectGapPx(const cv::Rect& a, const cv::Rect& b) {
  const int gap_x = std::max({0, a.x - (b.x + b.width), b.x - (a.x + a.width)});
  const int gap_y = std::max({0, a.y - (b.y + b.height), b.y - (a.y + a.height)});
  return std::max(gap_x, gap_y);
}

std::string FuseOptions::Check() const {
  if (gap_px < 0) return "FuseOptions.gap_px must be >= 0, got " + std::to_string(gap_px);
  if (!(std::isfinite(disparity_tolerance_px) && disparity_tolerance_px >= 0))
    return "FuseOptions.disparity_tolerance_px must be finite and >= 0, got " +
           std::to_string(disparity_tolerance_px);
  if (!(std::isfinite(disparity_tolerance_rel) && disparity_tolerance_rel >= 0 &&
        disparity_tolerance_rel < 1))
    return "FuseOptions.disparity_tolerance_rel must be in [0, 1), got " +
           std::to_string(disparity_tolerance_rel);
  return {};
}

FuseOptions FuseOptions::ForImageWidth(int width_px) {
  if (width_px <= 0)
    throw std::invalid_argument("FuseOptions::ForImageWidth: width must be > 0, got " +
                                std::to_string(width_px));
  FuseOptions o;
  const double scale = width_px / 160.0;
  o.gap_px = static_cast<int>(std::lround(o.gap_px * scale));
  o.disparity_tolerance_px *= scale;
  return o;
}

int FuseWindowsByRange(const std::vector<RangedWindow>& in, const FuseOptions& options,
                       std::vector<RangedWindow>& out) {
  if (&in == &out) throw std::invalid_argument("FuseWindowsByRange: `out` aliases `in`");
  if (const std::string error = options.Check(); !error.empty())
    throw std::invalid_argument("FuseWindowsByRange: " + error);
  out.assign(in.begin(), in.end());
  for (size_t i = 0; i < out.size(); ++i) {
    if (!std::isfinite(out[i].disparity_px))
      throw std::invalid_argument("FuseWindowsByRange: window " + std::to_string(i) + " (index " +
                                  std::to_string(out[i].index) + ") has a non-finite disparity");
    // Weights >= 1 so that a degenerate zero-area rect still counts a little.
    if (out[i].member_area_px <= 0) out[i].member_area_px = std::max(1, out[i].rect.area());
    if (out[i].members < 1) out[i].members = 1;
  }
  const auto agree = [&](const RangedWindow& a, const RangedWindow& b) {
    const double tolerance =
        std::max(options.disparity_tolerance_px,
                 options.disparity_tolerance_rel *
                     std::max(std::abs(a.disparity_px), std::abs(b.disparity_px)));
    return std::abs(a.disparity_px - b.disparity_px) <= tolerance;
  };
  int fusions = 0;
  bool changed = true;
  while (changed) {
    changed = false;
    for (size_t i = 0; i < out.size(); ++i) {
      for (size_t j = i + 1; j < out.size();) {
        RangedWindow& a = out[i];
        const RangedWindow& b = out[j];
        if (RectGapPx(a.rect, b.rect) <= options.gap_px && agree(a, b)) {
          // Weights: member areas (a larger block's disparity rests on more
          // of the target).
          const double wa = static_cast<double>(a.member_area_px);
          const double wb = static_cast<double>(b.member_area_px);
          a.disparity_px = (wa * a.disparity_px + wb * b.disparity_px) / (wa + wb);
          if (b.member_area_px > a.member_area_px) a.index = b.index;
          a.rect |= b.rect;
          a.members += b.members;
          a.member_area_px += b.member_area_px;
          out[j] = out.back();
          out.pop_back();
          ++fusions;
          changed = true;
          j = i + 1;  // a grew and moved in disparity: re-test its partners
        } else {
          ++j;
        }
      }
    }
  }
  return fusions;
}

int DropNearDuplicateWindows(std::span<const cv::Rect> rects, std::span<const int> order,
                             double min_iou, const cv::Size& image, int cell_px,
                             NearDuplicateWorkspace& ws, std::vector<cv::Rect>& kept,
                             std::vector<int>* kept_index) {
  if (!(min_iou > 0 && min_iou <= 1))
    throw std::invalid_argument("DropNearDuplicateWindows: min_iou must be in (0, 1]");
  if (cell_px < 1) throw std::invalid_argument("DropNearDuplicateWindows: cell_px must be >= 1");
  const cv::Rect frame(0, 0, image.width, image.height);
  kept.clear();
  if (kept_index) kept_index->clear();
  const int cols = (image.width + cell_px - 1) / cell_px, rows = (image.height + cell_px - 1) / cell_px;
  ws.cell_head.assign(static_cast<size_t>(cols) * rows, -1);
  ws.entry_next.clear();
  ws.entry_kept.clear();
  ws.tested.clear();
  int dropped = 0, visit = 0;
  for (const int i : order) {
    ++visit;  // the stamp of this visit in `tested` (an index may come twice)
    if (i < 0 || static_cast<size_t>(i) >= rects.size())
      throw std::invalid_argument("DropNearDuplicateWindows: order names no rect");
    const cv::Rect& r = rects[i];
    if (r.width <= 0 || r.height <= 0 || (r & frame) != r)
      throw std::invalid_argument("DropNearDuplicateWindows: rect outside the image or empty");
    // The cells r covers; a kept window sharing a pixel with r is listed in
    // at least one of them.
    const int c0 = r.x / cell_px, c1 = (r.x + r.width - 1) / cell_px;
    const int r0 = r.y / cell_px, r1 = (r.y + r.height - 1) / cell_px;
    bool duplicate = false;
    for (int cy = r0; cy <= r1 && !duplicate; ++cy) {
      for (int cx = c0; cx <= c1 && !duplicate; ++cx) {
        for (int e = ws.cell_head[cy * cols + cx]; e >= 0; e = ws.entry_next[e]) {
          const int k = ws.entry_kept[e];
          if (ws.tested[k] == visit) continue;  // met in an earlier cell
          ws.tested[k] = visit;
          const cv::Rect& other = kept[k];
          const double inter = (r & other).area();
          if (inter > 0 && inter >= min_iou * (r.area() + other.area() - inter)) {
            duplicate = true;
            break;
          }
        }
      }
    }
    if (duplicate) {
      ++dropped;
      continue;
    }
    const int k = static_cast<int>(kept.size());
    kept.push_back(r);
    if (kept_index) kept_index->push_back(i);
    ws.tested.push_back(0);
    for (int cy = r0; cy <= r1; ++cy) {
      for (int cx = c0; cx <= c1; ++cx) {
        ws.entry_next.push_back(ws.cell_head[cy * cols + cx]);
        ws.entry_kept.push_back(k);
        ws.cell_head[cy * cols + cx] = static_cast<int>(ws.entry_kept.size()) - 1;
      }
    }
  }
  return dropped;
}

}  // namespace raven
