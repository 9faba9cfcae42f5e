// The supplementary grayscale image of thesis section 3.3: "the left image
// is averaged across its color planes to create a supplementary grayscale
// image", and the right one likewise.
//
// Rounding: gray = round((B + G + R) / 3). A sum of three integers divided
// by 3 has fractional part 0, 1/3 or 2/3, never 1/2, so round-to-nearest is
// unambiguous and equals the integer form (B + G + R + 1) / 3 with truncating
// division; both functions below compute exactly that.
//
// Note that this is the plain mean the thesis uses, not cv::COLOR_BGR2GRAY's
// luma weights (0.114 B + 0.587 G + 0.299 R).
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>

namespace raven {

// (B + G + R + 1) / 3 of one pixel: the definition every function below
// implements.
constexpr uint8_t SupplementaryGrayOf(int b, int g, int r) {
  return static_cast<uint8_t>((b + g + r + 1) / 3);
}

// One row: cols BGR pixels at bgr -> cols gray values at gray (the fast
// kernel, for stages that stream an image row by row).
void SupplementaryGrayRow(const uint8_t* bgr, uint8_t* gray, int cols);

// Plain reference implementation, one pixel at a time; kept to test the
// fast one against (STYLE.md "Hot loops"). bgr: non-empty CV_8UC3, any
// stride. gray is (re)allocated to CV_8UC1 of bgr's size only when needed
// and must not share memory with bgr. Throws std::invalid_argument for
// another type, an empty image, or overlapping memory.
void SupplementaryGrayReference(const cv::Mat& bgr, cv::Mat& gray);

// Same result bit for bit, over row pointers with OpenCV's universal
// intrinsics (16 pixels per step where SIMD is available) and a scalar tail;
// same preconditions. About 15x the reference and 4x cv::transform with
// weights 1/3 on 640x480.
void SupplementaryGray(const cv::Mat& bgr, cv::Mat& gray);

}  // namespace raven
