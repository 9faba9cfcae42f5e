// Horizontal-only binomial blur of a grayscale image, the first step of
// scheme (d), horizontally blurred half contrast (thesis 4.3.1, Figure 4.2):
// "By blurring the image horizontally, fewer background points are
// extracted, and at least the pole supporting the stop sign is illuminated
// with features."
//
// Kernel 1 x k, k odd, weights C(k-1, i) / 2^(k-1) (k = 3: [1 2 1] / 4,
// k = 5: [1 4 6 4 1] / 16). Fixed point, exact:
//   out(x) = (sum_i C(k-1, i) * in(x - r + i) + 2^(k-2)) >> (k-1),  r = (k-1)/2,
// i.e. the weighted mean rounded half up; columns outside the image repeat
// the edge column (replicate border). k = 1 copies the image.
#pragma once

#include <opencv2/core.hpp>

namespace raven {

// The widest kernel: k = 9 keeps every weighted sum (at most 255 * 2^8)
// within 16 bits, which the SIMD path relies on.
inline constexpr int kMaxHorizontalBlurWidth = 9;

// gray: non-empty CV_8UC1, any stride; blurred is (re)allocated to gray's
// size only when needed and must not share memory with gray. width: odd, in
// [1, kMaxHorizontalBlurWidth]. Throws std::invalid_argument otherwise.
// Per-pixel reference.
void HorizontalBinomialBlurReference(const cv::Mat& gray, int width, cv::Mat& blurred);

// The same bit for bit: row pointers, kernel width a template parameter,
// 16 pixels per step with OpenCV's universal intrinsics (the last interior
// step overlapping the previous one) and the scalar border rule for the
// outer (width - 1) / 2 columns.
void HorizontalBinomialBlur(const cv::Mat& gray, int width, cv::Mat& blurred);

}  // namespace raven
