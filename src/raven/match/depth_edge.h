// The depth-edge test (beyond the thesis): tells a window that lies across
// a depth edge from one on a single object, by corresponding its left and
// right halves apart.
//
// Why: feature group correspondence (3.6) gives a window one disparity, the
// one at which its horizontal colour band matches best; when the window
// straddles an object's side and what lies beyond it (a bin-sized window
// over a vehicle's flank and the road beside it, a region fill over a
// tree's edge and the scenery behind), the band's texture is the edge's,
// and the window is reported at the object's range while most of it is
// elsewhere: on the `raven` drives these made most of the phantoms the
// world limits left (windows 17-49 % on an object).
//
// How: the window's left and right halves are each corresponded near the
// window's disparity (search_px; the pipeline's correspondence
// options and colour balance). When both are accepted and their
// disparities differ by more than max(tolerance_px, tolerance_rel x the
// window's disparity), and one of them is within tolerance_px of the
// window's own, the window straddles a depth edge: its match came from
// that half, which, at its own disparity, is the detection. A half that
// cannot be matched on its own (no texture, ambiguous) says nothing, and
// neither do halves that both miss the window's disparity (each a mixture,
// like the halves of a triangle, each with background beside a slanted
// side): the window is kept as it is.
//
// The interior test (InteriorAgrees), of the same family: a window's
// interior (the window less interior_cut of its width on each side)
// corresponded near the window's disparity, searched as the halves are.
// When it is accepted at a disparity beyond the tolerance, the window's
// match came from its left and right borders, which belong to something
// else - sky or a far facade seen between two trees, whose region fill is
// bounded by the trees' edges and whose band matches at the trees'
// disparity - and the window is dropped. An interior that cannot be
// matched (no texture, ambiguous) says nothing.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "raven/match/feature_group_correspondence.h"

namespace raven {

struct DepthEdgeOptions {
  // Windows narrower than this are not tested (a half of fewer than three
  // columns is mostly its edge pixels); 0: the test is off. Measured on the
  // `raven` drives (seeds 1-3, the calibrated rig; phantoms per frame,
  // confidence of detection, median |w|): off 0.72, 0.930, 11.3 %; 6 px
  // 0.49, 0.934, 11.8 %; 4 px 0.47, 0.932, 12.0 %; 8 px 0.56, 0.930,
  // 11.4 %. The hd drive: phantoms 5.58 -> 4.48, every target's confidence
  // and error the same.
  int min_width_px = 6;
  // The halves are at different ranges when their disparities differ by
  // more than max(tolerance_px, tolerance_rel * disparity), and the matched
  // half is within tolerance_px of the window's disparity. A half's band is
  // half as long as the window's and noisier: with 1 px alone (0.47
  // phantoms) target windows split too (|w| 12.6 %); with 0.35 of the
  // disparity only clear steps do (0.49, 11.8 %). Dropping the window
  // instead of keeping its matched half: 0.37 phantoms but confidence 0.917.
  // Without the matched half's agreement with the window, a yield sign's
  // window at hd was split (its halves mixtures) and lost.
  double tolerance_px = 1.0;
  double tolerance_rel = 0.35;
  // Disparities searched for each half around the window's: the tolerance
  // (rounded up) plus this margin either way, pixels (a step the tolerance
  // counts must be found, and little more).
  int search_px = 3;
  // The interior test (windows at least min_width_px wide): on by default.
  // Measured on the `raven` drives (seeds 1-3, the calibrated rig, second
  // colour fits on; phantoms per frame, confidence of detection averaged
  // per target): off 0.43, 0.948; a quarter cut 0.39, 0.948; a third 0.34,
  // 0.941 (yield and the vehicle lose frames); a sixth 0.41, 0.948. The hd
  // drive: phantoms 4.58 -> 3.30, every target's confidence and error the
  // same.
  bool interior_test = true;
  double interior_cut = 0.25;  // of the window's width, each side: (0, 0.5)
  std::string Check() const;
};

struct DepthEdgeSplit {
  bool straddles = false;   // the halves are at different ranges
  cv::Rect half;            // when straddles: the half the window's match came from
  double disparity_px = 0;  // ... and its own disparity
};

// Tests `window` (right-image pixels, inside the image), corresponded at
// disparity_px. left/right/correspondence/left_from_aligned: as for the
// CorrespondWindows pass that corresponded the window, whose workspace (and
// its colour balance) this reuses. Throws std::invalid_argument on bad
// options.
DepthEdgeSplit SplitAtDepthEdge(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                                double disparity_px, const DepthEdgeOptions& options,
                                const CorrespondenceOptions& correspondence,
                                CorrespondenceWorkspace& workspace,
                                const cv::Matx23d* left_from_aligned = nullptr);

// The interior test: false when `window` (at least options.min_width_px
// wide; options.interior_test) has an interior that matches, near
// disparity_px, at a disparity more than max(tolerance_px, tolerance_rel x
// disparity_px) away (the window's match came from its borders); true
// otherwise, untested windows included. Arguments as for SplitAtDepthEdge.
bool InteriorAgrees(const cv::Mat& left, const cv::Mat& right, const cv::Rect& window,
                    double disparity_px, const DepthEdgeOptions& options,
                    const CorrespondenceOptions& correspondence, CorrespondenceWorkspace& workspace,
                    const cv::Matx23d* left_from_aligned = nullptr);

}  // namespace raven
