// What a user does with a dense disparity map: look at it (colour map),
// measure with it (depth in metres from the rig) and walk around it (a
// coloured point cloud). ColouriseDisparity is also what a live display
// calls per frame (it writes into the caller's image and allocates nothing
// once that image has the right size); DenseDepthView does matching and
// colouring in one call per frame.
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

#include "raven/core/rig.h"
#include "raven/dense/dense_matcher.h"
#include "raven/dense/dense_options.h"

namespace raven::dense {

struct ColouriseOptions {
  // Disparities mapped to the ends of the colour map, pixels. max <= min:
  // the range of the finite values in the map.
  double min_disparity_px = 0.0;
  double max_disparity_px = -1.0;
  int colormap = 20;  // cv::ColormapTypes; 20 = cv::COLORMAP_TURBO (near: red, far: blue)
  cv::Vec3b unknown_bgr{0, 0, 0};  // colour of unknown (non-finite) pixels
};

// disparity: CV_32FC1, +inf (any non-finite) where unknown. out: CV_8UC3 BGR.
// Throws std::invalid_argument on another type.
void ColouriseDisparity(const cv::Mat& disparity, const ColouriseOptions& options, cv::Mat& out);

// Colour options for a matcher's search range: min_disparity_px and
// max_disparity_px fixed to [options.min_disparity, options.max_disparity],
// so that a colour means the same disparity in every frame of a live view
// (the automatic range of ColouriseOptions{} would rescale frame by frame).
ColouriseOptions ColouriseForRange(const DenseOptions& options);

// The live depth view (`raven run --dense`): one call per frame computes the
// dense disparity of a rectified pair and colours it.
//
//   raven::dense::DenseOptions options;      // max_disparity, threads, ...
//   options.max_disparity = 127;
//   options.threads = 2;
//   raven::dense::DenseDepthView depth(options);   // once
//   ...
//   const cv::Mat& view_bgr = depth.Update(left, right);  // per frame
//   cv::imshow("depth", view_bgr);
//
// It owns a DenseMatcher (worker threads, pyramid, census planes, cost
// buffers), the frame's DenseResult and the view image: after the first
// frame of a size nothing is allocated. The view is LEFT-reference, like the
// disparity map (CONTRACT: left pixel x shows right pixel x - d): it lines up
// with the left image, not with the right one that boxes refer to. Near is
// red, far blue (turbo), unknown pixels black (none with hole filling on).
// Not thread-safe: one Update at a time.
class DenseDepthView {
 public:
  // Throws std::invalid_argument when options.Check() fails.
  explicit DenseDepthView(const DenseOptions& options);
  DenseDepthView(const DenseOptions& options, const ColouriseOptions& colour);

  // left, right: a rectified pair, same size, CV_8UC1 or CV_8UC3 (BGR), as
  // DenseMatcher::Compute takes (throws std::invalid_argument otherwise).
  // Returns the colour-mapped disparity, CV_8UC3 BGR, the left image's size;
  // valid (and overwritten in place) until the next Update.
  const cv::Mat& Update(const cv::Mat& left, const cv::Mat& right);

  // The last frame's disparity map (CV_32FC1, +inf unknown), status and
  // timings (stats.total_ms: the matcher; colour_ms: the colouring).
  const DenseResult& result() const { return result_; }
  const cv::Mat& view() const { return view_; }
  double colour_ms() const { return colour_ms_; }
  const DenseMatcher& matcher() const { return matcher_; }
  const ColouriseOptions& colour() const { return colour_; }

 private:
  DenseMatcher matcher_;
  ColouriseOptions colour_;
  DenseResult result_;
  cv::Mat view_;
  double colour_ms_ = 0;
};

// The focal length, in pixels of images image_width wide, that goes with the
// rig: M2's fx with a calibration, else (rig width / 2) / tan(hfov / 2), the
// view-angle model of eq. 3-7 at the optical axis; scaled by image_width /
// rig.image_width for images resized from the rig's. Throws
// std::invalid_argument on a bad rig or width.
double DenseFocalLengthPx(const Rig& rig, int image_width);

// Depth z = f * baseline / d in metres (eq. 3-15 for rectified pinhole
// cameras), per pixel of the disparity map, +inf where the disparity is
// unknown or <= 0. The cameras' z axes are parallel, so this is z in the
// CONTRACT frame for the left image's pixels. depth: CV_32FC1.
void DisparityToDepth(const cv::Mat& disparity, double focal_px, double baseline_m, cv::Mat& depth);

struct PointCloudStats {
  int points = 0;  // written vertices
};

// Writes a binary little-endian PLY of one coloured vertex (float x, y, z;
// uchar red, green, blue) per known pixel of the LEFT-reference disparity map,
// in the CONTRACT frame: origin at the RIGHT camera's optical centre, x
// right, y up, z forward, metres. Left pixel (x, y) with disparity d is right
// pixel (x - d, y), so with z = f b / d,
//   X = (x - d - cx) z / f,  Y = -(y - cy) z / f,  Z = z,
// which equals the left camera's ray shifted by the baseline (the left camera
// sits at X = -b). cx, cy: principal point; < 0 picks the image centre
// ((w - 1) / 2, (h - 1) / 2). colour: the left image, CV_8UC3 BGR or
// CV_8UC1, same size. Points farther than max_depth_m (> 0) are skipped.
// Atomic; throws std::runtime_error naming the path on I/O failure.
PointCloudStats WritePointCloudPly(const std::filesystem::path& path, const cv::Mat& disparity,
                                   const cv::Mat& colour, double focal_px, double baseline_m, double cx = -1,
                                   double cy = -1, double max_depth_m = 0);

}  // namespace raven::dense
