// Merging object windows: the last step of histogram zooming (thesis 3.5,
// "all overlapping windows are unioned together") and the two remedies for
// BLOCKING that the thesis proposes - a close target broken into several
// windows, each treated as an object (4.3.2, Figure 4.5):
//  - 4.5.1: "eliminating all overlapping target windows except the one with
//    the largest area" - tighter windows, better size measurements;
//  - 4.3.3: "fusing windows that have approximately the same location" -
//    location includes range, known only after correspondence (3.6), so it
//    is a separate step the pipeline runs on windows with disparities.
// All pure functions on small vectors (tens of windows); no allocation when
// the vectors have capacity.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <vector>

namespace raven {

// An object window found by histogram zooming, in right-image pixels.
struct ZoomWindow {
  cv::Rect rect;            // [x, y, w, h], right-image pixels, zero-based
  int feature_count = 0;    // feature points inside rect
  double edge_density = 0;  // collective edge density of rect, features per
                            // pixel of perimeter (3.5; see EdgeDensities)
  int grid = 0;             // histogram grid of the seed bin: 0 = the thesis's
                            // grid, 1 = the half-bin offset grid
  cv::Point bin;            // seed bin: (column, row) in that grid; after a
                            // merge, the bin of the member with most features
  int merged = 1;           // zoom windows this one stands for (itself
                            // included): > 1 after unions, or when kKeepLargest
                            // dropped overlapping windows in its favour
};

// What to do with overlapping zoom windows (rectangles sharing a pixel;
// touching ones do not overlap).
enum class OverlapMerge {
  kUnion,        // thesis 3.5: repeatedly replace two overlapping windows by
                 // their bounding rectangle until none overlap
  kKeepLargest,  // thesis 4.5.1: by decreasing area, keep a window unless it
                 // overlaps a larger kept one (greedy, like non-maximum
                 // suppression: a small window that overlaps only a dropped
                 // medium one survives)
  kNone,         // keep every window (exact duplicates are still removed)
};

// "union", "keep-largest", "none" (for options files, CLI, reports).
const char* OverlapMergeName(OverlapMerge mode);

struct MergeStats {
  int duplicates_removed = 0;   // windows with a rect equal to another's
  int unions_made = 0;          // kUnion: pairs replaced by their bounding rect
  int dropped_overlapping = 0;  // kKeepLargest: windows dropped for a larger one
};

// Removes exact duplicates (all modes: two bins that zoom onto the same
// object give the same rect), then merges per `mode`, in place. The result
// is in row-major order of the rects' top-left corners (then by size).
// feature_count and edge_density of a unioned window are those of its
// richest member: the caller recounts them on the new rect (HistogramZoom
// does, with its feature table). Throws std::invalid_argument on an
// unknown mode.
void MergeOverlappingWindows(OverlapMerge mode, std::vector<ZoomWindow>& windows,
                             MergeStats& stats);

// ---- Fusing by range (4.3.3) ------------------------------------------

// A window with the disparity that correspondence (3.6) found for it.
struct RangedWindow {
  cv::Rect rect;               // right-image pixels
  double disparity_px = 0;     // positive (CONTRACT): right column c is at
                               // left column c + disparity
  int index = -1;              // opaque to the fusion: the caller's id. A fused
                               // window carries the index of its heavier part
                               // (larger member area; for two single windows,
                               // the larger window)
  int members = 1;             // input windows fused into this one
  int64_t member_area_px = 0;  // sum of the members' areas (px^2), the weights
                               // of their disparities; <= 0 on input means
                               // max(1, rect.area())
};

struct FuseOptions {
  // Largest gap between two rectangles, in pixels along x and along y, for
  // them to be "at about the same place": 0 = touching or overlapping only.
  // Blocks of one target (Figure 4.5) touch or overlap or are split by a
  // featureless stripe of a pixel or two. 2 px at 160x120, scaled with the
  // width by ForImageWidth.
  int gap_px = 2;
  // Disparities agree when |d_a - d_b| <= max(disparity_tolerance_px,
  // disparity_tolerance_rel * max(|d_a|, |d_b|)). 1 px: the thesis's typical
  // correspondence error ("The error in this case is one pixel", 4.4);
  // scaled with the width by ForImageWidth (disparities are in pixels).
  double disparity_tolerance_px = 1.0;
  // 10%: at close range, where blocking happens (4.4: 3-7 target sizes),
  // disparities are large and one-pixel agreement is too strict; 10% of
  // disparity is about 10% of range, the thesis's typical position error.
  double disparity_tolerance_rel = 0.10;

  // Empty when valid, else a message naming the bad field.
  std::string Check() const;
  // The defaults, with the pixel fields scaled by width_px / 160.
  static FuseOptions ForImageWidth(int width_px);
};

// Fuses windows at about the same place and range: repeatedly replaces two
// windows whose rects are within gap_px of each other and whose disparities
// agree by one window - the bounding rect, the member-area-weighted mean
// disparity - until no pair qualifies (the comparison uses the fused
// disparity, so a chain of small steps does not drift into one window).
// Pairs are tried in input order, so the output is deterministic. `out` is
// overwritten (capacity reused; may not alias `in`). Returns the number of
// fusions made (in.size() - out.size()). Throws std::invalid_argument when
// the options are invalid or a disparity is not finite.
int FuseWindowsByRange(const std::vector<RangedWindow>& in, const FuseOptions& options,
                       std::vector<RangedWindow>& out);

// ---- Near-duplicate windows ------------------------------------------

// A grid of cells over the image, each listing the kept windows that touch
// it, so that a window is compared only with the kept windows near it. Its
// vectors keep their capacity between frames.
struct NearDuplicateWorkspace {
  std::vector<int> cell_head;   // per cell: first entry, -1 when empty
  std::vector<int> entry_next;  // per entry: next entry of its cell, -1 at the end
  std::vector<int> entry_kept;  // per entry: index into `kept`
  std::vector<int> tested;      // per kept window: the last candidate compared with it
};

// Visits rects in `order` and keeps each unless it overlaps an already kept
// one with an intersection over union of at least min_iou (sharing a pixel,
// and inter >= min_iou * union). kept: the kept rects in visiting order
// (overwritten); kept_index, when given: the index into rects of each kept
// one (overwritten). The same answer as comparing each with every kept window,
// in time proportional to the neighbours: cell_px is the grid's cell side
// (about the windows' size). Returns the number dropped. Rects must lie
// inside image; throws std::invalid_argument otherwise, or when min_iou is
// not in (0, 1] or cell_px < 1.
int DropNearDuplicateWindows(std::span<const cv::Rect> rects, std::span<const int> order,
                             double min_iou, const cv::Size& image, int cell_px,
                             NearDuplicateWorkspace& workspace, std::vector<cv::Rect>& kept,
                             std::vector<int>* kept_index = nullptr);

// True when a and b share at least one pixel.
inline bool RectsOverlap(const cv::Rect& a, const cv::Rect& b) { return (a & b).area() > 0; }

// The gap between two rects along x and along y (0 when they touch or
// overlap along that axis), pixels: the larger of the two.
int RectGapPx(const cv::Rect& a, const cv::Rect& b);

}  // namespace raven
