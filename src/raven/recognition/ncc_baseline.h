// The baseline the thesis asked for (5.2: "implement at least one baseline
// of comparison"): what a user would pick first for labelling a boxed object
// -- normalised cross-correlation template matching with OpenCV
// (cv::matchTemplate's TM_CCOEFF_NORMED: invariant to gain and offset per
// image) against the same library views, resized to a common size, with one
// threshold per label chosen by the same leave-one-out rule as the
// nominal-frequency library (object_library.h), so that the two differ only
// in the method. The correlation is computed as matchTemplate defines it,
// but as one dot product with each template's precomputed zero-mean,
// unit-norm vector (calling matchTemplate once per template costs ~150 us
// of call overhead each: 0.2 s per object with 1280 views, which would
// compare set-up costs, not methods); the tests check it against
// matchTemplate.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "raven/recognition/object_library.h"

namespace raven::recognition {

struct NccBaselineOptions {
  // Object and templates are resized to size_px x size_px (the signature's
  // 16 px: the same information budget per object).
  int size_px = 16;
  // As LibraryBuildOptions::margin_position.
  double margin_position = 0.5;
  // Choose the thresholds by leave-one-out (V^2 correlations: seconds for a
  // thousand views). false: every threshold 0.5 (for timing only).
  bool leave_one_out = true;

  std::string Check() const;
};

class NccBaseline {
 public:
  // views: the library's images (BGR, or BGRA whose alpha is ignored). Throws
  // std::invalid_argument for empty input, a label with fewer than two views
  // or bad options.
  NccBaseline(const std::vector<LabelledImage>& views, const NccBaselineOptions& options = {});

  struct Result {
    int label_index = -1;  // -1: no label
    double ncc = -1;       // best correlation over all templates
  };
  // The object in box of bgr (CV_8UC3; box clipped to the image).
  Result Classify(const cv::Mat& bgr, const cv::Rect& box);
  // Best correlation per label (for curves): 1 - ncc is the distance that
  // the threshold is on.
  void LabelCorrelations(const cv::Mat& bgr, const cv::Rect& box, std::vector<double>& out);

  // TM_CCOEFF_NORMED of two CV_8UC3 images of one size, as
  // cv::matchTemplate computes it (per-channel means removed; 0 when either
  // is flat), by the precomputed-vector path Classify uses. Throws
  // std::invalid_argument for other types or sizes.
  static double Correlation(const cv::Mat& a, const cv::Mat& b);

  const std::vector<std::string>& labels() const { return labels_; }
  // Accept label t when 1 - ncc <= thresholds()[t].
  const std::vector<double>& thresholds() const { return thresholds_; }

 private:
  void Prepare(const cv::Mat& bgr, const cv::Rect& box, cv::Mat& out) const;
  // Zero-mean (per channel), unit-norm vector of a CV_8UC3 image: 3 *
  // pixels floats to out.
  static void Normalise(const cv::Mat& image, float* out);
  static double Dot(const float* a, const float* b, int n);

  NccBaselineOptions options_;
  std::vector<std::string> labels_;
  std::vector<int> template_label_;
  int vector_size_ = 0;             // 3 * size_px^2
  std::vector<float> templates_;    // per template its Normalise vector, vector_size_ floats
  std::vector<double> thresholds_;
  cv::Mat object_;
  std::vector<float> object_vector_;
};

}  // namespace raven::recognition
