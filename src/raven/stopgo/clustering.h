// Stop&Go data clustering (thesis Appendix A.5, Figures A.11, A.12):
// validated points grouped into objects by a histogram of their range.
//
// "Histogramming is only used in the z-direction. The x and y-directions
// have multiple peaks per object [Figure A.11] [...] The first step is to
// z-histogram the data. Then all local maxima and surrounding foothills are
// grouped as individual objects. Each object location with respect to the
// image plane is determined, using an average of all coordinates of
// features representing the object. A bounding rectangle is fit to the
// features on the image plane. The calculated distance is applied to the
// center pixel of the bounding rectangle to determine the real-world
// coordinates of the object."
//
// Choices the text leaves open, and why:
// - Bins. The histogram's bins are uniform in DISPARITY, disparity_bin_px
//   wide (default one pixel): a z-histogram whose bin at range z is the
//   range resolution there, z^2 / (f s) per pixel. Matches have integer
//   disparities (A.3), so their ranges take only the values f s / d; bins
//   uniform in z would be finer than those steps far away (a far object's
//   points, split between two neighbouring disparities, land in two peaks
//   with empty bins between: A.9's "peaks unnoticed") and coarser than the
//   separation of objects near by (two objects pooled in one bin).
// - Foothills. Each run of non-empty bins is cut at its valleys: from a
//   local maximum the bins on both sides belong to it as long as the counts
//   do not rise again (a 1-D watershed). Empty bins always separate. A
//   valley bin goes with the peak on its left (farther range).
// - The calculated distance. The mean disparity of the object's features,
//   triangulated at the rectangle's centre pixel (the pipeline does that
//   through the rig's geometry, raven/range MapWindow). The mean is taken in
//   disparity, not in z: the features of one object have one true
//   disparity, and the quantisation of integer disparities is symmetric in
//   d, not in z = f s / d (averaging z is biased by var(d) / d^2).
//   mean_point_m keeps the plain average of the feature coordinates too.
// - Image-plane split (an addition, on by default; off = the thesis's
//   clustering). A range peak holds everything at that range: a sign on
//   the right verge, a tree on the left one, a car in between, and the
//   wrong matches of the whole image that happen to have that disparity.
//   Each peak's features are split into connected groups: two features are
//   linked when they lie in the same or 8-adjacent cells of a grid on the
//   image plane AND in the same or neighbouring disparity bins (26-
//   connectivity in (column cell, row cell, bin)). The cell is link_gap_m
//   wide at the peak's range (link_gap_m * d / s pixels, d the peak's mean
//   disparity, s the baseline), at least min_link_gap_px. The disparity
//   condition keeps apart what touches on the image plane but lies at
//   different ranges within one peak's foothills (a sign against the tree
//   behind it). Unlike x or y histogramming this does not split an object
//   at internal gaps narrower than the link gap.
// - Thin appendages (an addition, on by default). A group's rows whose
//   features span fewer than min_row_span_fraction of the group's widest
//   row are trimmed from its top and bottom: a sign's post, a tree's trunk
//   join the face above them on the image plane but would stretch the
//   rectangle far below the object.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "raven/stopgo/points.h"

namespace raven::stopgo {

struct ClusteringOptions {
  // z-histogram bin width in disparity pixels, > 0. Default 1: one bin per
  // integer disparity, the range resolution of the matches.
  double disparity_bin_px = 1.0;
  // Smallest object, in features. Default 8: a few wrong matches at one
  // range are not an object; a sign 20 px wide already gives dozens.
  int min_features = 8;
  // Image-plane split of each peak (see above). Off: one object per peak.
  bool split_image_plane = true;
  // Link gap on the image plane, metres at the peak's range. Default
  // 0.02 m. Measured on the ideal drive at 640x480 (`raven eval`,
  // confidence over all targets, phantoms per frame): without the split
  // (the thesis's clustering) 0.01, 38; at 0.25 m 0.50, 34; 0.1 m 0.75,
  // 12; 0.05 m 0.76, 2.1; 0.03 m 0.76, 0.22; 0.02 m 0.76, 0.10. Wrong
  // matches (A.3 leaves 45 % of the matches on the targets wrong, spread
  // over all disparities) fall into every range peak all over the image;
  // a wide gap chains them into image-wide "objects" that swallow the
  // targets, a narrow one leaves them in groups too small to count
  // (min_features). Below 0.05 m the 2-px floor decides at all but the
  // nearest ranges (0.02 m exceeds 2 px only nearer than 4.7 m at
  // 640x480).
  double link_gap_m = 0.02;
  // The link gap is at least this, pixels, >= 1. Default 2: it bridges a
  // one-pixel break in the chain of features along an edge. Measured
  // (confidence over all targets): ideal drive at 640x480 0.80 with 1 px
  // but the objects fall apart into single edges (width errors 56 %
  // against 35 %), 0.76 with 2 px, 0.67 with 3 px (clutter chains); hd
  // drive at 1280x720 0.90, 0.92, 0.86. ForImageWidth lowers it to 1 px
  // for small images.
  int min_link_gap_px = 2;
  // Thin-row trimming (see above), a fraction of the widest row; 0
  // disables. Default 0.4. Measured (confidence over all targets; ideal
  // drive at 640x480, the same with seed 2, hd drive): 0.56 / - / -
  // without trimming (the signs' posts pull the rectangles off the sign
  // faces), 0.75 / 0.78 / 0.93 at 0.25, 0.76 / 0.79 / 0.92 at 0.4; 0.4
  // also lifts the worst target of seed 2 over normalized distances 5-30
  // from 0.79 to 0.81, but trims the tips of diamond signs: height errors
  // 42 % against 34 % at 0.25.
  double min_row_span_fraction = 0.4;

  std::string Check() const;

  // The defaults for an image width: below 320 px (the thesis's 160x120
  // cameras) min_features 4 and min_link_gap_px 1, else the defaults above.
  // A sign at 20 m is 6 px wide at 160x120: it gives a handful of
  // matches, and a 2-px gap there chains it to its neighbours. Measured on
  // the ideal drive at 160x120 (confidence, all targets): 0.24 with 8 and
  // 2 px, 0.27 with 4 and 2 px, 0.44 with 5 and 1 px, 0.52 with 4 and 1 px.
  // At 640 and 1280 px the defaults stay: 1 px splits objects into single
  // edges, and scaling min_features with the width (16 at 1280) lowers the
  // confidence (hd drive 0.92 -> 0.85, ideal drive at 640x480 with 16:
  // 0.76 -> 0.69).
  static ClusteringOptions ForImageWidth(int width);
};

// One object: a group of features at one range.
struct RangeObject {
  cv::Rect rect;                 // bounding rectangle of its features, right-image pixels
  double mean_disparity_px = 0;  // mean of its features' disparities (pixels)
  Eigen::Vector3d mean_point_m = Eigen::Vector3d::Zero();  // mean of its features' coordinates
  int features = 0;              // features in it (after trimming)
  int peak = 0;                  // its z-histogram peak, 0 = farthest
};

struct ClusteringResult {
  int bins = 0;            // z-histogram bins
  int peaks = 0;           // local maxima with their foothills
  int objects = 0;         // == objects.size()
  int features_used = 0;   // features in objects
  int features_dropped = 0;  // in groups smaller than min_features, or trimmed
};

// Buffers reused across frames: sized once per resolution, capacity kept.
struct ClusteringWorkspace {
  std::vector<int> counts, peak_of_bin;  // z-histogram and the peak of each bin
  std::vector<int> order, peak_start;    // point indices sorted by peak, offsets per peak
  std::vector<int> scratch;              // counting-sort buffer
  std::vector<int> cell_label, previous_label;  // grid cell -> compact cell id (this bin, the
                                               // bin before), -1 when empty
  std::vector<int> cells, parent;        // compact cell -> grid cell; union-find forest
  std::vector<int> group_of_cell, point_group;  // compact cell -> group; peak position -> group
  std::vector<int> positions, group_start;      // peak positions sorted by group, offsets per group
  std::vector<int> row_min, row_max;            // per image row: column span of one group
};

// Cuts a histogram into peaks with their foothills (see above): peak_of_bin
// gets, for every bin, the index of its peak (0, 1, ... from the first bin)
// or -1 for an empty bin. Returns the number of peaks.
int SegmentPeaks(const std::vector<int>& counts, std::vector<int>& peak_of_bin);

// Groups the points into objects. image_size: the right image's (for the
// grid); baseline_m: the rig's, > 0. objects is cleared and refilled
// (capacity kept), in order of increasing disparity (far to near), then of
// first appearance. Throws std::invalid_argument when options fail Check(),
// baseline_m <= 0, or a point lies outside image_size.
ClusteringResult ClusterByRange(const std::vector<FeaturePoint>& points, cv::Size image_size,
                                double baseline_m, const ClusteringOptions& options,
                                std::vector<RangeObject>& objects, ClusteringWorkspace& workspace);

}  // namespace raven::stopgo
