#include "raven/core/supplementary_gray.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/core/hal/intrin.hpp>

namespace raven {
namespace {

void CheckInput(const cv::Mat& bgr, const cv::Mat& gray, const char* function) {
  // Writing gray while reading bgr from the same memory would read pixels
  // already overwritten (or, for the same object, freed by create()).
  if (&bgr == &gray)
    throw std::invalid_argument(std::string(function) + ": gray must not be the bgr image");
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw std::invalid_argument(std::string(function) + ": expected a non-empty CV_8UC3 image, got " +
                                (bgr.empty() ? std::string("an empty one")
                                             : cv::typeToString(bgr.type())));
}

void CheckNoOverlap(const cv::Mat& bgr, const cv::Mat& gray, const char* function) {
  if (gray.datastart < bgr.dataend && bgr.datastart < gray.dataend)
    throw std::invalid_argument(std::string(function) + ": gray must not share memory with bgr");
}

// (S + 1) / 3 for S = B + G + R in [0, 765] as a multiply and shift:
// 43691 / 2^17 exceeds 1/3 by 2.5e-6, which adds less than 1/3 to x / 3 for
// any x below 2^17, so the truncated quotient is exact far beyond the 766
// that occurs (the tests check every sum). The 16-bit high-half multiply
// gives the same in SIMD lanes: (x * 43691) >> 16 >> 1.
constexpr uint32_t kThirdMultiplier = 43691;
constexpr int kThirdShift = 17;

inline uint8_t MeanOfThree(uint32_t b, uint32_t g, uint32_t r) {
  return static_cast<uint8_t>(((b + g + r + 1) * kThirdMultiplier) >> kThirdShift);
}

}  // namespace

void SupplementaryGrayReference(const cv::Mat& bgr, cv::Mat& gray) {
  CheckInput(bgr, gray, "SupplementaryGrayReference");
  gray.create(bgr.size(), CV_8UC1);
  CheckNoOverlap(bgr, gray, "SupplementaryGrayReference");
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b& p = bgr.at<cv::Vec3b>(y, x);
      // round((B + G + R) / 3): the mean the thesis forms (3.3).
      const double mean = (static_cast<double>(p[0]) + p[1] + p[2]) / 3.0;
      gray.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(mean));
    }
  }
}

void SupplementaryGray(const cv::Mat& bgr, cv::Mat& gray) {
  CheckInput(bgr, gray, "SupplementaryGray");
  gray.create(bgr.size(), CV_8UC1);
  CheckNoOverlap(bgr, gray, "SupplementaryGray");
  for (int y = 0; y < bgr.rows; ++y) SupplementaryGrayRow(bgr.ptr<uint8_t>(y), gray.ptr<uint8_t>(y), bgr.cols);
}

void SupplementaryGrayRow(const uint8_t* src, uint8_t* dst, int cols) {
  {
    int x = 0;
#if CV_SIMD128
    // 16 pixels per step: deinterleave B, G, R; widen to 16 bits (the sum
    // + 1 is at most 766); divide by 3 with the high-half multiply; narrow.
    constexpr int kLanes = cv::v_uint8x16::nlanes;
    const cv::v_uint16x8 one = cv::v_setall_u16(1);
    const cv::v_uint16x8 multiplier = cv::v_setall_u16(static_cast<uint16_t>(kThirdMultiplier));
    for (; x + kLanes <= cols; x += kLanes) {
      cv::v_uint8x16 b, g, r;
      cv::v_load_deinterleave(src + 3 * x, b, g, r);
      cv::v_uint16x8 b_lo, b_hi, g_lo, g_hi, r_lo, r_hi;
      cv::v_expand(b, b_lo, b_hi);
      cv::v_expand(g, g_lo, g_hi);
      cv::v_expand(r, r_lo, r_hi);
      const cv::v_uint16x8 sum_lo = b_lo + g_lo + r_lo + one;
      const cv::v_uint16x8 sum_hi = b_hi + g_hi + r_hi + one;
      const cv::v_uint16x8 mean_lo = cv::v_shr<kThirdShift - 16>(cv::v_mul_hi(sum_lo, multiplier));
      const cv::v_uint16x8 mean_hi = cv::v_shr<kThirdShift - 16>(cv::v_mul_hi(sum_hi, multiplier));
      cv::v_store(dst + x, cv::v_pack(mean_lo, mean_hi));
    }
#endif
    for (; x < cols; ++x) dst[x] = MeanOfThree(src[3 * x], src[3 * x + 1], src[3 * x + 2]);
  }
}

}  // namespace raven
