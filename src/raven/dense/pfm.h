// Portable float maps, the format of the Middlebury stereo evaluation and of
// `raven disparity --out` (CONTRACT): a text header "Pf" (one channel) or
// "PF" (three), "width height", and a scale whose sign gives the byte order
// (negative: little-endian), then 32-bit floats row by row from the BOTTOM
// row up. Unknown disparities are +inf.
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

namespace raven::dense {

// Writes a CV_32FC1 (Pf) or CV_32FC3 (PF, channels as stored) map,
// little-endian (scale -1), atomically (temporary file, then rename).
// Throws std::invalid_argument on another type, std::runtime_error naming
// the path on I/O failure.
void WritePfm(const std::filesystem::path& path, const cv::Mat& map);

// Reads either byte order; returns CV_32FC1 for Pf, CV_32FC3 for PF, rows
// top to bottom. Throws std::runtime_error naming the path and what is wrong
// (missing file, bad header, truncated data).
cv::Mat ReadPfm(const std::filesystem::path& path);

}  // namespace raven::dense
