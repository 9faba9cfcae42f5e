#include "raven/features/horizontal_blur.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/features/row_kernels.h"

namespace raven {
namespace {

// C(width - 1, i) for i in [0, width).
constexpr std::array<int, kMaxHorizontalBlurWidth> BinomialWeights(int width) {
  std::array<int, kMaxHorizontalBlurWidth> w{};
  w[0] = 1;
  for (int n = 1; n < width; ++n)
    for (int i = n; i > 0; --i) w[i] += w[i - 1];
  return w;
}

void CheckBlurArguments(const cv::Mat& gray, int width, const cv::Mat& blurred,
                        const char* function) {
  if (gray.empty() || gray.type() != CV_8UC1)
    throw std::invalid_argument(std::string(function) + ": expected a non-empty CV_8UC1 image, got " +
                                (gray.empty() ? std::string("an empty one")
                                              : cv::typeToString(gray.type())));
  if (width < 1 || width > kMaxHorizontalBlurWidth || width % 2 == 0)
    throw std::invalid_argument(std::string(function) + ": width must be odd in [1, " +
                                std::to_string(kMaxHorizontalBlurWidth) + "], got " +
                                std::to_string(width));
  if (&gray == &blurred)
    throw std::invalid_argument(std::string(function) + ": blurred must not be the input image");
}

void CheckNoOverlap(const cv::Mat& gray, const cv::Mat& blurred, const char* function) {
  if (blurred.datastart < gray.dataend && gray.datastart < blurred.dataend)
    throw std::invalid_argument(std::string(function) + ": blurred must not share memory with gray");
}

// One output pixel with the replicate border; the scalar path of the fast
// version (borders and tail) and, through the same formula, the reference.
template <int kWidth>
inline uint8_t BlurPixelClamped(const uint8_t* row, int cols, int x) {
  constexpr int kRadius = (kWidth - 1) / 2;
  constexpr std::array<int, kMaxHorizontalBlurWidth> kWeights = BinomialWeights(kWidth);
  int sum = 1 << (kWidth - 1) >> 1;  // rounding: half of the divisor (0 for k = 1)
  for (int i = 0; i < kWidth; ++i) {
    const int xi = std::clamp(x - kRadius + i, 0, cols - 1);
    sum += kWeights[i] * row[xi];
  }
  return static_cast<uint8_t>(sum >> (kWidth - 1));
}

template <int kWidth>
void BlurRow(const uint8_t* in, uint8_t* out, int cols) {
  static_assert(kWidth % 2 == 1 && kWidth >= 1 && kWidth <= kMaxHorizontalBlurWidth,
                "odd kernel width in [1, 9]: larger sums overflow the 16-bit lanes");
  constexpr int kRadius = (kWidth - 1) / 2;
  constexpr std::array<int, kMaxHorizontalBlurWidth> kWeights = BinomialWeights(kWidth);
  static_assert(255 * (1 << (kWidth - 1)) + (1 << (kWidth - 1)) / 2 <= 65535,
                "weighted sums must fit 16 bits");
  int x = 0;
  for (; x < std::min(kRadius, cols); ++x) out[x] = BlurPixelClamped<kWidth>(in, cols, x);
#if CV_SIMD128
  // Interior: every tap inside the row. Symmetric weights: add the mirrored
  // taps first, then multiply once per pair.
  const cv::v_uint16x8 rounding = cv::v_setall_u16(static_cast<uint16_t>((1 << (kWidth - 1)) >> 1));
  const auto step = [&](int x0) {
    cv::v_uint16x8 acc0, acc1;
    cv::v_expand(cv::v_load(in + x0), acc0, acc1);
    const cv::v_uint16x8 centre_weight = cv::v_setall_u16(static_cast<uint16_t>(kWeights[kRadius]));
    acc0 = cv::v_mul_wrap(acc0, centre_weight) + rounding;
    acc1 = cv::v_mul_wrap(acc1, centre_weight) + rounding;
    for (int d = 1; d <= kRadius; ++d) {
      cv::v_uint16x8 a0, a1, b0, b1;
      cv::v_expand(cv::v_load(in + x0 - d), a0, a1);
      cv::v_expand(cv::v_load(in + x0 + d), b0, b1);
      const cv::v_uint16x8 w = cv::v_setall_u16(static_cast<uint16_t>(kWeights[kRadius - d]));
      // No lane exceeds 65535 (static_assert above): the saturating adds
      // never saturate.
      acc0 += cv::v_mul_wrap(a0 + b0, w);
      acc1 += cv::v_mul_wrap(a1 + b1, w);
    }
    cv::v_store(out + x0, cv::v_pack(cv::v_shr<kWidth - 1>(acc0), cv::v_shr<kWidth - 1>(acc1)));
  };
  for (; x + 16 + kRadius <= cols; x += 16) step(x);
  // The rest of the interior: one step overlapping the previous (same
  // values rewritten) instead of a scalar tail; the last kRadius columns
  // need the border rule below.
  if (x > kRadius && x < cols - kRadius) {
    step(cols - kRadius - 16);
    x = cols - kRadius;
  }
#endif
  for (; x < cols; ++x) out[x] = BlurPixelClamped<kWidth>(in, cols, x);
}

}  // namespace

void HorizontalBinomialBlurReference(const cv::Mat& gray, int width, cv::Mat& blurred) {
  CheckBlurArguments(gray, width, blurred, "HorizontalBinomialBlurReference");
  blurred.create(gray.size(), CV_8UC1);
  CheckNoOverlap(gray, blurred, "HorizontalBinomialBlurReference");
  const int radius = (width - 1) / 2;
  const std::array<int, kMaxHorizontalBlurWidth> weights = BinomialWeights(width);
  const int shift = width - 1;  // the weights sum to 2^(width - 1)
  for (int y = 0; y < gray.rows; ++y)
    for (int x = 0; x < gray.cols; ++x) {
      int sum = 0;
      for (int i = 0; i < width; ++i) {
        // Replicate border: a column left of 0 or right of cols - 1 reads
        // the edge column.
        const int xi = std::clamp(x - radius + i, 0, gray.cols - 1);
        sum += weights[i] * gray.at<uint8_t>(y, xi);
      }
      // Round half up: add half of the divisor 2^shift.
      const int half = shift > 0 ? 1 << (shift - 1) : 0;
      blurred.at<uint8_t>(y, x) = static_cast<uint8_t>((sum + half) >> shift);
    }
}

void HorizontalBinomialBlur(const cv::Mat& gray, int width, cv::Mat& blurred) {
  CheckBlurArguments(gray, width, blurred, "HorizontalBinomialBlur");
  blurred.create(gray.size(), CV_8UC1);
  CheckNoOverlap(gray, blurred, "HorizontalBinomialBlur");
  for (int y = 0; y < gray.rows; ++y)
    features_internal::HorizontalBinomialBlurRow(gray.ptr<uint8_t>(y), blurred.ptr<uint8_t>(y), gray.cols,
                                                 width);
}

}  // namespace raven

namespace raven::features_internal {

void HorizontalBinomialBlurRow(const uint8_t* in, uint8_t* out, int cols, int width) {
  switch (width) {
    case 1: std::memcpy(out, in, static_cast<size_t>(cols)); return;
    case 3: BlurRow<3>(in, out, cols); return;
    case 5: BlurRow<5>(in, out, cols); return;
    case 7: BlurRow<7>(in, out, cols); return;
    case 9: BlurRow<9>(in, out, cols); return;
  }
}

}  // namespace raven::features_internal
