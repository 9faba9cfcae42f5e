// The inner loops of coarse-to-fine matching (thesis 3.8, Figure 3.14):
// weighted L1 distances between an object's signature values and a library
// view's, one level at a time. Two builds of the same loops: a portable one
// (OpenCV universal intrinsics, 4 lanes; what the x86-64 baseline, SSE2,
// gives) and, on x86-64 CPUs that have them, AVX2 + FMA (8 lanes, fused
// multiply-add), chosen at run time, since Debian's amd64 baseline has no
// AVX. Within one kernel set every path adds its terms in one fixed order,
// so a level's pruned ratio and its full distance are the same to the bit;
// the two sets differ in the last bits only (FMA rounds once).
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace raven::recognition {

struct MatchKernels {
  const char* name = "";
  // sum_i w_i |a_i - v_i| over n values.
  float (*weighted_l1)(const float* w, const float* a, const float* v, int n) = nullptr;
  // weighted_l1(w, a, v, n) * scale to the bit, or some value above 1 as
  // soon as a partial sum shows that the whole would be above 1 (terms are
  // never negative, so the partial sums only grow).
  float (*bounded_ratio)(const float* w, const float* a, const float* v, int n, float scale) = nullptr;
  // One finer level for the candidates still alive: candidate c's row
  // starts at c * stride in weights and values (already offset to the
  // level), n values; ratio = bounded_ratio(..., inverse[c]). Keeps, in
  // order and in place, the candidates with ratio <= 1, adds their ratio to
  // ratio_sum[c] and returns how many were kept.
  int (*prune_level)(const float* weights, const float* values, size_t stride, const float* object, int n,
                     const float* inverse, int* candidates, int alive, float* ratio_sum) = nullptr;
  // The coarsest level for candidates [first, last) of a class stored
  // value-major (value k of candidate c at k * count + c), n < 8 values
  // per candidate: ratio_c = weighted_l1 * inverse[c], to the bit. Each c
  // with ratio_c <= 1 is appended to candidates (ratio into ratio_sum[c]);
  // returns how many were appended.
  int (*coarse_level)(const float* weights, const float* values, const float* inverse, size_t count,
                      const float* object, int n, int first, int last, int* candidates, float* ratio_sum) = nullptr;
};

// The rows the kernels read: 64-byte aligned, so that with levels padded to
// 8 values (ObjectRecognizer) every 8-lane load is aligned and none
// straddles two cache lines.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* p, size_t) { ::operator delete(p, kAlign); }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const { return true; }
};
using MatchRow = std::vector<float, CacheLineAllocator<float>>;

// Values per level in the kernels' rows: n rounded up to a multiple of 8
// (zero weights and values in the padding add exact zeros), except short
// sums (n < 8), which stay as they are so that they keep the scalar order
// the coarse-level kernel uses. Each level's row starts at a multiple of 8.
inline int PaddedLevelValues(int n) { return n < 8 ? n : (n + 7) / 8 * 8; }
inline int LevelRowSpan(int n) { return (n + 7) / 8 * 8; }

// The portable kernels (any CPU).
const MatchKernels& PortableMatchKernels();
// The AVX2 + FMA kernels, or nullptr when this build or this CPU lacks them.
const MatchKernels* Avx2MatchKernels();
// The fastest kernels this CPU runs.
const MatchKernels& BestMatchKernels();

}  // namespace raven::recognition
