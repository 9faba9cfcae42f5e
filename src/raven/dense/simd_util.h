// Small helpers over OpenCV's universal intrinsics that the dense matcher's
// kernels share. Internal to raven_dense.
#pragma once

#include <opencv2/core/hal/intrin.hpp>

// RAVEN_DENSE_SIMD: 1 where OpenCV's 128-bit universal intrinsics are
// available (SSE2 on x86-64, NEON on ARM). Defining RAVEN_DENSE_NO_SIMD
// builds the plain loops instead, which keep every kernel working elsewhere
// (and let the bit-exact tests check them too).
#if CV_SIMD128 && !defined(RAVEN_DENSE_NO_SIMD)
#define RAVEN_DENSE_SIMD 1
#else
#define RAVEN_DENSE_SIMD 0
#endif

namespace raven::dense {

#if RAVEN_DENSE_SIMD
// Lanes 0..15 -> 15..0. OpenCV's v_reverse for bytes stores and reloads
// element by element without SSSE3; two word shuffles and a byte swap
// within words stay in registers on plain SSE2.
inline cv::v_uint8x16 ReverseBytes(const cv::v_uint8x16& v) {
  const cv::v_uint16x8 words = cv::v_reverse(cv::v_reinterpret_as_u16(v));
  return cv::v_reinterpret_as_u8(cv::v_shl<8>(words) | cv::v_shr<8>(words));
}
#endif

}  // namespace raven::dense
