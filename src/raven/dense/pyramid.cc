#include "raven/dense/pyramid.h"

#include <algorithm>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/dense/simd_util.h"

namespace raven::dense {

void HalveImageRows(const cv::Mat& src, cv::Mat& dst, int y0, int y1) {
  const int w = src.cols, h = src.rows, wd = dst.cols;
  for (int y = y0; y < y1; ++y) {
    const uint8_t* a = src.ptr<uint8_t>(std::min(2 * y, h - 1));
    const uint8_t* b = src.ptr<uint8_t>(std::min(2 * y + 1, h - 1));
    uint8_t* out = dst.ptr<uint8_t>(y);
    int x = 0;
#if RAVEN_DENSE_SIMD
    // 16 outputs from 32 inputs per row: as 16-bit lanes the low byte is the
    // even pixel and the high byte the odd one.
    const cv::v_uint16x8 low = cv::v_setall_u16(0x00ff), two = cv::v_setall_u16(2);
    for (; 2 * x + 32 <= w; x += 16) {
      cv::v_uint16x8 sum[2];
      for (int i = 0; i < 2; ++i) {
        const cv::v_uint16x8 ra = cv::v_reinterpret_as_u16(cv::v_load(a + 2 * x + 16 * i));
        const cv::v_uint16x8 rb = cv::v_reinterpret_as_u16(cv::v_load(b + 2 * x + 16 * i));
        sum[i] = (ra & low) + cv::v_shr<8>(ra) + (rb & low) + cv::v_shr<8>(rb) + two;
      }
      cv::v_store(out + x, cv::v_pack(cv::v_shr<2>(sum[0]), cv::v_shr<2>(sum[1])));
    }
#endif
    for (; x < wd; ++x) {
      const int x0 = 2 * x, x1 = std::min(2 * x + 1, w - 1);
      out[x] = static_cast<uint8_t>((a[x0] + a[x1] + b[x0] + b[x1] + 2) >> 2);
    }
  }
}

}  // namespace raven::dense
