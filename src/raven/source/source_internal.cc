#include "raven/source/source_internal.h"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace raven::source_internal {

std::string SizeString(cv::Size size) { return SizeString(size.width, size.height); }

std::string SizeString(int64_t width, int64_t height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

std::string ToBgr8(const cv::Mat& src, cv::Mat& scratch, cv::Mat& dst) {
  if (src.empty()) return "empty image";
  const cv::Mat* eight_bit = &src;
  if (src.depth() == CV_16U) {
    // Full range onto full range: 65535 -> 255, 257 k -> k.
    src.convertTo(scratch, CV_8U, 255.0 / 65535.0);
    eight_bit = &scratch;
  } else if (src.depth() != CV_8U) {
    return "unsupported image type " + cv::typeToString(src.type());
  }
  switch (eight_bit->channels()) {
    case 1:
      cv::cvtColor(*eight_bit, dst, cv::COLOR_GRAY2BGR);
      return {};
    case 3:
      eight_bit->copyTo(dst);
      return {};
    case 4:
      cv::cvtColor(*eight_bit, dst, cv::COLOR_BGRA2BGR);
      return {};
    default:
      return "unsupported image type " + cv::typeToString(src.type());
  }
}

std::string CheckPairSize(cv::Size left, const std::string& left_name, cv::Size right,
                          const std::string& right_name, const SourceOptions& options) {
  if (left != right)
    return left_name + " is " + SizeString(left) + " but " + right_name + " is " +
           SizeString(right);
  if (options.expected_size && left != *options.expected_size)
    return left_name + " and " + right_name + " are " + SizeString(left) +
           " but the rig expects " + SizeString(*options.expected_size);
  return {};
}

void CheckOptionsOrThrow(const SourceOptions& options) {
  const std::string error = options.Check();
  if (!error.empty()) throw std::invalid_argument("source options: " + error);
}

}  // namespace raven::source_internal
