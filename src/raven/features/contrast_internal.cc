#include "raven/features/contrast_internal.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace raven::contrast_internal {

void CheckOptionsOrThrow(const ContrastOptions& options, const char* function) {
  const std::string error = options.Check();
  if (!error.empty()) throw std::invalid_argument(std::string(function) + ": ContrastOptions." + error);
}

void CheckImageOrThrow(const cv::Mat& image, int type, const FeatureSet& out, const char* function) {
  if (image.empty() || image.type() != type)
    throw std::invalid_argument(std::string(function) + ": expected a non-empty " +
                                cv::typeToString(type) + " image, got " +
                                (image.empty() ? std::string("an empty one")
                                               : cv::typeToString(image.type()) + " " +
                                                     std::to_string(image.cols) + "x" +
                                                     std::to_string(image.rows)));
  if (&image == &out.classes || (out.classes.data != nullptr && image.datastart < out.classes.dataend &&
                                 out.classes.datastart < image.dataend))
    throw std::invalid_argument(std::string(function) +
                                ": the image must not share memory with the output classes");
}

void PrepareFeatureSet(const cv::Size& size, FeatureSet& out) {
  const bool resized = out.classes.size() != size || out.classes.type() != CV_8UC1;
  out.classes.create(size, CV_8UC1);
  out.points.clear();
  if (resized) {
    const size_t expected = static_cast<size_t>(size.area()) / 8;
    if (out.points.capacity() < expected) out.points.reserve(expected);
  }
}

void ClearBorder(FeatureSet& out) {
  cv::Mat& classes = out.classes;
  if (classes.empty()) return;
  std::memset(classes.ptr<uint8_t>(0), kNoFeature, static_cast<size_t>(classes.cols));
  std::memset(classes.ptr<uint8_t>(classes.rows - 1), kNoFeature, static_cast<size_t>(classes.cols));
  for (int y = 1; y + 1 < classes.rows; ++y) {
    uint8_t* row = classes.ptr<uint8_t>(y);
    row[0] = kNoFeature;
    row[classes.cols - 1] = kNoFeature;
  }
}

ContrastResult MakeResult(const FeatureSet& out, const ContrastOptions& options) {
  ContrastResult result;
  result.feature_count = static_cast<int>(out.points.size());
  const int rows = out.classes.rows, cols = out.classes.cols;
  result.classified_pixels = rows >= 3 && cols >= 3 ? (rows - 2) * (cols - 2) : 0;
  if (options.compute_class_histogram)
    for (const cv::Point& p : out.points) ++result.class_histogram[out.classes.at<uint8_t>(p.y, p.x)];
  return result;
}

}  // namespace raven::contrast_internal
