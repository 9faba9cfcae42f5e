// Helpers shared by the stereo sources of this folder. Not part of the
// stage's public interface: include only from src/raven/source/*.cc and the
// tests.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "raven/source/stereo_source.h"

namespace raven::source_internal {

// "160x120".
std::string SizeString(cv::Size size);
std::string SizeString(int64_t width, int64_t height);

// Converts what a backend delivered to CV_8UC3 BGR in dst (reusing dst):
// 1 channel is replicated, 4 channels drop alpha, 16-bit samples are scaled
// by 255/65535 and rounded. scratch holds the 8-bit intermediate for 16-bit
// input. Returns empty, or what cannot be converted ("unsupported image
// type 32FC1"). src must not share memory with dst.
std::string ToBgr8(const cv::Mat& src, cv::Mat& scratch, cv::Mat& dst);

// Checks a pair's sizes: left against right, then against
// options.expected_size. Returns empty, or the reason naming both images
// ("left.avi#3 is 160x120 but right.avi#3 is 80x60").
std::string CheckPairSize(cv::Size left, const std::string& left_name, cv::Size right,
                          const std::string& right_name, const SourceOptions& options);

// Throws std::invalid_argument("source options: " + error) when
// options.Check() fails.
void CheckOptionsOrThrow(const SourceOptions& options);

}  // namespace raven::source_internal
