// 16 interleaved BGR pixels (48 bytes) as three planes by byte shuffles, for
// the AVX2 kernels (window fitting's row masks, the colour classifier's
// planes, the registration points' green channel): Debian's SSE2 baseline
// build deinterleaves without shuffles, several instructions a byte.
#pragma once

#include <array>
#include <cstdint>

#include "raven/core/cpu_features.h"

#ifdef RAVEN_HAVE_AVX2_TARGET
namespace raven {

// The byte of a 48-byte block of 16 BGR pixels that lane k of channel c's
// plane takes from the block's 16-byte part `part` (-1: none, a zero byte).
constexpr std::array<int8_t, 16> BgrPlaneShuffle(int c, int part) {
  std::array<int8_t, 16> m{};
  for (int k = 0; k < 16; ++k) {
    const int at = 3 * k + c - 16 * part;
    m[k] = at >= 0 && at < 16 ? static_cast<int8_t>(at) : int8_t{-1};
  }
  return m;
}
alignas(16) inline constexpr std::array<std::array<std::array<int8_t, 16>, 3>, 3> kBgrPlaneShuffles = {{
    {BgrPlaneShuffle(0, 0), BgrPlaneShuffle(0, 1), BgrPlaneShuffle(0, 2)},
    {BgrPlaneShuffle(1, 0), BgrPlaneShuffle(1, 1), BgrPlaneShuffle(1, 2)},
    {BgrPlaneShuffle(2, 0), BgrPlaneShuffle(2, 1), BgrPlaneShuffle(2, 2)},
}};

// Channel c (0 B, 1 G, 2 R) of the 16 pixels whose 48 bytes are a0, a1, a2.
RAVEN_TARGET_AVX2 inline __m128i BgrPlane8(__m128i a0, __m128i a1, __m128i a2, int c) {
  const auto m = [&](int part) {
    return _mm_load_si128(reinterpret_cast<const __m128i*>(kBgrPlaneShuffles[c][part].data()));
  };
  return _mm_or_si128(_mm_or_si128(_mm_shuffle_epi8(a0, m(0)), _mm_shuffle_epi8(a1, m(1))), _mm_shuffle_epi8(a2, m(2)));
}

// The 16 pixels' three 16-byte parts at p.
struct BgrBlock16 {
  __m128i a0, a1, a2;
};
RAVEN_TARGET_AVX2 inline BgrBlock16 LoadBgrBlock16(const uint8_t* p) {
  return {_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)),
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16)),
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 32))};
}
RAVEN_TARGET_AVX2 inline __m128i BgrPlane8(const BgrBlock16& block, int c) {
  return BgrPlane8(block.a0, block.a1, block.a2, c);
}

}  // namespace raven
#endif
