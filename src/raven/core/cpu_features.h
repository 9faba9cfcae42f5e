// Run-time CPU dispatch for the few hot loops that have an AVX2 + FMA
// build beside their portable one (recognition's match kernels and warp):
// Debian's amd64 baseline is SSE2, so AVX2 code is compiled per function
// (RAVEN_TARGET_AVX2) and called only when the CPU reports both features.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define RAVEN_HAVE_AVX2_TARGET 1
// Compiles one function (and what it inlines) for AVX2 + FMA.
#define RAVEN_TARGET_AVX2 __attribute__((target("avx2,fma")))
#include <immintrin.h>
#endif

namespace raven {

// True when this build has AVX2 functions and this CPU runs them.
inline bool CpuHasAvx2Fma() {
#ifdef RAVEN_HAVE_AVX2_TARGET
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

#ifdef RAVEN_HAVE_AVX2_TARGET
// The sum of a vector's 8 floats, in one fixed order (halves, then pairs,
// then the last two), for the AVX2 kernels.
RAVEN_TARGET_AVX2 inline float Avx2HorizontalSum(__m256 x) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(x), _mm256_extractf128_ps(x, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_movehdup_ps(s));
  return _mm_cvtss_f32(s);
}
#endif

}  // namespace raven
