#include "raven/recognition/match_kernels.h"

#include <cmath>

#include <opencv2/core/hal/intrin.hpp>

#include "raven/core/cpu_features.h"

#ifdef RAVEN_HAVE_AVX2_TARGET
#include <immintrin.h>
#define RAVEN_AVX2 RAVEN_TARGET_AVX2
#endif

namespace raven::recognition {
namespace {

// ---- Portable: OpenCV's 4-lane universal intrinsics ------------------------

// Short sums (the coarsest level: one sub-image of 3 to 5 values, where most
// views are pruned) stay scalar; longer ones run four lanes at a time, since
// a scalar sum is one chain of dependent adds at about 4 cycles per value.
template <bool kBounded>
float PortableSum(const float* w, const float* a, const float* v, int n, float scale) {
  if (n < 8) {
    float sum = 0.0f;
    for (int i = 0; i < n; ++i) sum += w[i] * std::abs(a[i] - v[i]);
    return sum * scale;
  }
  int i = 0;
  cv::v_float32x4 acc0 = cv::v_setzero_f32(), acc1 = cv::v_setzero_f32();
  for (; i + 16 <= n; i += 16) {
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 4), cv::v_abs(cv::v_load(a + i + 4) - cv::v_load(v + i + 4)), acc1);
    acc0 = cv::v_fma(cv::v_load(w + i + 8), cv::v_abs(cv::v_load(a + i + 8) - cv::v_load(v + i + 8)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 12), cv::v_abs(cv::v_load(a + i + 12) - cv::v_load(v + i + 12)), acc1);
    if (kBounded && i + 16 < n) {
      const float partial = cv::v_reduce_sum(acc0 + acc1) * scale;
      if (partial > 1.0f) return partial;
    }
  }
  if (i + 8 <= n) {
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
    acc1 = cv::v_fma(cv::v_load(w + i + 4), cv::v_abs(cv::v_load(a + i + 4) - cv::v_load(v + i + 4)), acc1);
    i += 8;
  }
  for (; i + 4 <= n; i += 4)
    acc0 = cv::v_fma(cv::v_load(w + i), cv::v_abs(cv::v_load(a + i) - cv::v_load(v + i)), acc0);
  float sum = cv::v_reduce_sum(acc0 + acc1);
  for (; i < n; ++i) sum += w[i] * std::abs(a[i] - v[i]);
  return sum * scale;
}

float PortableWeightedL1(const float* w, const float* a, const float* v, int n) {
  return PortableSum<false>(w, a, v, n, 1.0f);
}
float PortableBoundedRatio(const float* w, const float* a, const float* v, int n, float scale) {
  return PortableSum<true>(w, a, v, n, scale);
}

int PortablePruneLevel(const float* weights, const float* values, size_t stride, const float* object, int n,
                       const float* inverse, int* candidates, int alive, float* ratio_sum) {
  int kept = 0;
  for (int i = 0; i < alive; ++i) {
    const int c = candidates[i];
    const size_t offset = static_cast<size_t>(c) * stride;
    const float ratio = PortableSum<true>(weights + offset, object, values + offset, n, inverse[c]);
    if (ratio <= 1.0f) {
      candidates[kept++] = c;
      ratio_sum[c] += ratio;
    }
  }
  return kept;
}

// Four candidates at a time; each lane adds its terms in PortableSum's
// short, scalar order, so the ratios are the same to the bit.
int PortableCoarseLevel(const float* weights, const float* values, const float* inverse, size_t count,
                        const float* object, int n, int first, int last, int* candidates, float* ratio_sum) {
  int alive = 0;
  int c = first;
#if CV_SIMD128
  alignas(16) float ratios[4];
  for (; c + 4 <= last; c += 4) {
    cv::v_float32x4 sum = cv::v_setzero_f32();
    for (int k = 0; k < n; ++k) {
      const size_t at = static_cast<size_t>(k) * count + c;
      sum = sum + cv::v_load(weights + at) * cv::v_abs(cv::v_setall_f32(object[k]) - cv::v_load(values + at));
    }
    cv::v_store(ratios, sum * cv::v_load(inverse + c));
    for (int j = 0; j < 4; ++j)
      if (ratios[j] <= 1.0f) {
        candidates[alive++] = c + j;
        ratio_sum[c + j] = ratios[j];
      }
  }
#endif
  for (; c < last; ++c) {
    float sum = 0.0f;
    for (int k = 0; k < n; ++k) {
      const size_t at = static_cast<size_t>(k) * count + c;
      sum += weights[at] * std::abs(object[k] - values[at]);
    }
    const float ratio = sum * inverse[c];
    if (ratio <= 1.0f) {
      candidates[alive++] = c;
      ratio_sum[c] = ratio;
    }
  }
  return alive;
}

const MatchKernels kPortable{"portable", PortableWeightedL1, PortableBoundedRatio, PortablePruneLevel,
                             PortableCoarseLevel};

#ifdef RAVEN_HAVE_AVX2_TARGET
// ---- AVX2 + FMA: 8 lanes ----------------------------------------------------
// A partial sum is checked every 32 values, not 16: the horizontal sum and
// its branch cost about as much as 8 fused terms, and a pruned candidate
// that would have stopped 16 values earlier costs only two more.

RAVEN_AVX2 inline __m256 AbsDiff(__m256 a, __m256 v) {
  return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), _mm256_sub_ps(a, v));
}

// fma(w, |a - v|, acc) on one float, the scalar lanes' order.
RAVEN_AVX2 inline float ScalarTerm(float w, float a, float v, float acc) {
  const __m128 d = _mm_andnot_ps(_mm_set_ss(-0.0f), _mm_sub_ss(_mm_set_ss(a), _mm_set_ss(v)));
  return _mm_cvtss_f32(_mm_fmadd_ss(_mm_set_ss(w), d, _mm_set_ss(acc)));
}

template <bool kBounded>
RAVEN_AVX2 float Avx2Sum(const float* w, const float* a, const float* v, int n, float scale) {
  if (n < 8) {
    float sum = 0.0f;
    for (int i = 0; i < n; ++i) sum = ScalarTerm(w[i], a[i], v[i], sum);
    return sum * scale;
  }
  int i = 0;
  __m256 acc0 = _mm256_setzero_ps(), acc1 = _mm256_setzero_ps();
  for (; i + 32 <= n; i += 32) {
    acc0 = _mm256_fmadd_ps(_mm256_loadu_ps(w + i), AbsDiff(_mm256_loadu_ps(a + i), _mm256_loadu_ps(v + i)), acc0);
    acc1 = _mm256_fmadd_ps(_mm256_loadu_ps(w + i + 8),
                           AbsDiff(_mm256_loadu_ps(a + i + 8), _mm256_loadu_ps(v + i + 8)), acc1);
    acc0 = _mm256_fmadd_ps(_mm256_loadu_ps(w + i + 16),
                           AbsDiff(_mm256_loadu_ps(a + i + 16), _mm256_loadu_ps(v + i + 16)), acc0);
    acc1 = _mm256_fmadd_ps(_mm256_loadu_ps(w + i + 24),
                           AbsDiff(_mm256_loadu_ps(a + i + 24), _mm256_loadu_ps(v + i + 24)), acc1);
    if (kBounded && i + 32 < n) {
      const float partial = Avx2HorizontalSum(_mm256_add_ps(acc0, acc1)) * scale;
      if (partial > 1.0f) return partial;
    }
  }
  for (; i + 8 <= n; i += 8)
    acc0 = _mm256_fmadd_ps(_mm256_loadu_ps(w + i), AbsDiff(_mm256_loadu_ps(a + i), _mm256_loadu_ps(v + i)), acc0);
  if (i < n) {
    // The last 1..7 values: masked loads read zeros past n (w = 0 there).
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(n - i), lane);
    acc1 = _mm256_fmadd_ps(_mm256_maskload_ps(w + i, mask),
                           AbsDiff(_mm256_maskload_ps(a + i, mask), _mm256_maskload_ps(v + i, mask)), acc1);
  }
  return Avx2HorizontalSum(_mm256_add_ps(acc0, acc1)) * scale;
}

RAVEN_AVX2 float Avx2WeightedL1(const float* w, const float* a, const float* v, int n) {
  return Avx2Sum<false>(w, a, v, n, 1.0f);
}
RAVEN_AVX2 float Avx2BoundedRatio(const float* w, const float* a, const float* v, int n, float scale) {
  return Avx2Sum<true>(w, a, v, n, scale);
}

RAVEN_AVX2 int Avx2PruneLevel(const float* weights, const float* values, size_t stride, const float* object, int n,
                              const float* inverse, int* candidates, int alive, float* ratio_sum) {
  int kept = 0;
  for (int i = 0; i < alive; ++i) {
    const int c = candidates[i];
    const size_t offset = static_cast<size_t>(c) * stride;
    const float ratio = Avx2Sum<true>(weights + offset, object, values + offset, n, inverse[c]);
    if (ratio <= 1.0f) {
      candidates[kept++] = c;
      ratio_sum[c] += ratio;
    }
  }
  return kept;
}

// Eight candidates at a time, each lane in Avx2Sum's short, scalar order.
RAVEN_AVX2 int Avx2CoarseLevel(const float* weights, const float* values, const float* inverse, size_t count,
                               const float* object, int n, int first, int last, int* candidates, float* ratio_sum) {
  int alive = 0;
  int c = first;
  for (; c + 8 <= last; c += 8) {
    __m256 sum = _mm256_setzero_ps();
    for (int k = 0; k < n; ++k) {
      const size_t at = static_cast<size_t>(k) * count + c;
      sum = _mm256_fmadd_ps(_mm256_loadu_ps(weights + at),
                            AbsDiff(_mm256_set1_ps(object[k]), _mm256_loadu_ps(values + at)), sum);
    }
    const __m256 ratio = _mm256_mul_ps(sum, _mm256_loadu_ps(inverse + c));
    int kept = _mm256_movemask_ps(_mm256_cmp_ps(ratio, _mm256_set1_ps(1.0f), _CMP_LE_OQ));
    if (kept == 0) continue;
    alignas(32) float ratios[8];
    _mm256_store_ps(ratios, ratio);
    while (kept != 0) {
      const int j = __builtin_ctz(static_cast<unsigned>(kept));
      kept &= kept - 1;
      candidates[alive++] = c + j;
      ratio_sum[c + j] = ratios[j];
    }
  }
  for (; c < last; ++c) {
    float sum = 0.0f;
    for (int k = 0; k < n; ++k) {
      const size_t at = static_cast<size_t>(k) * count + c;
      sum = ScalarTerm(weights[at], object[k], values[at], sum);
    }
    const float ratio = sum * inverse[c];
    if (ratio <= 1.0f) {
      candidates[alive++] = c;
      ratio_sum[c] = ratio;
    }
  }
  return alive;
}

const MatchKernels kAvx2{"avx2", Avx2WeightedL1, Avx2BoundedRatio, Avx2PruneLevel, Avx2CoarseLevel};
#endif

}  // namespace
const MatchKernels& PortableMatchKernels() { return kPortable; }

const MatchKernels* Avx2MatchKernels() {
#ifdef RAVEN_HAVE_AVX2_TARGET
  if (CpuHasAvx2Fma()) return &kAvx2;
#endif
  return nullptr;
}

const MatchKernels& BestMatchKernels() {
  const MatchKernels* avx2 = Avx2MatchKernels();
  return avx2 != nullptr ? *avx2 : kPortable;
}

}  // namespace raven::recognition
