// Drawing the pipeline's objects over the right image, for the annotated
// video (raven run --video) and later the live display: the heads-up
// display of the thesis (3.2: "all objects ... are graphically represented
// to the user in real time").
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/io/records.h"

namespace raven {

struct AnnotateOptions {
  // The output is the input scaled by the smallest integer factor that makes
  // it at least this wide (nearest-neighbour, so pixels stay visible), pixels.
  int min_output_width_px = 640;
  bool draw_range = true;   // "12.3 m" above each window
  bool draw_size = false;   // "0.8 x 0.7 m" below each window
  std::string caption;      // drawn at the bottom left (e.g. "frame 12  3.1 ms")
};

// Integer scale factor AnnotateObjects uses for an image of this width.
int AnnotationScale(int width_px, const AnnotateOptions& options);

// right: CV_8UC3. out: the scaled copy with one box per object (colour by
// label: recognised objects green, unlabelled yellow) and its range/label.
// Truth boxes, when given, are drawn thin and gray underneath.
void AnnotateObjects(const cv::Mat& right, const std::vector<Detection>& objects,
                     const AnnotateOptions& options, cv::Mat& out,
                     const std::vector<TruthObject>* truth = nullptr);

}  // namespace raven
