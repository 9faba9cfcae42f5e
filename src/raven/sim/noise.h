// Deterministic pseudo-random building blocks of the simulator: integer
// hashes, value noise for procedural textures, and a portable Gaussian.
//
// Why our own: std::normal_distribution and std::uniform_real_distribution
// are implementation-defined, so the same --seed would give different images
// under libstdc++ and libc++. std::mt19937_64 itself is fully specified; the
// conversions below are too, so a seed means the same sequence everywhere.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace raven::sim {

// SplitMix64 finaliser: a good 64-bit mix, used to derive independent seeds
// (per frame, per camera, per texture) from the user's --seed.
uint64_t Mix64(uint64_t x);
inline uint64_t DeriveSeed(uint64_t seed, uint64_t stream, uint64_t index = 0) {
  return Mix64(Mix64(seed ^ Mix64(stream + 0x9e3779b97f4a7c15ull)) + index);
}

// Uniform double in [0, 1) with 53 random bits.
inline double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
inline double UniformRange(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * Uniform01(rng);
}

// Standard normal deviates by the Box-Muller transform, two at a time.
class GaussianSource {
 public:
  explicit GaussianSource(uint64_t seed) : rng_(seed) {}
  double Next();

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// 32-bit lattice hash of integer coordinates and a seed (for value noise).
// A murmur3-style mix of the three coordinates: cheap and without visible
// lattice artefacts at the scales we use. Inline: it is the inner loop of
// every procedural texture.
inline uint32_t HashLattice(int32_t x, int32_t y, int32_t z, uint32_t seed) {
  uint32_t h = seed * 0x9e3779b1u;
  h ^= static_cast<uint32_t>(x) * 0x85ebca6bu;
  h = (h << 13) | (h >> 19);
  h ^= static_cast<uint32_t>(y) * 0xc2b2ae35u;
  h = (h << 17) | (h >> 15);
  h ^= static_cast<uint32_t>(z) * 0x27d4eb2fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}

namespace noise_detail {
inline int32_t FastFloor(double x) {
  const auto i = static_cast<int32_t>(x);
  return i - (x < static_cast<double>(i) ? 1 : 0);
}
inline double Smooth(double t) { return t * t * (3.0 - 2.0 * t); }
inline double Mix(double a, double b, double t) { return a + (b - a) * t; }
inline double LatticeValue(int32_t x, int32_t y, int32_t z, uint32_t seed) {
  return static_cast<double>(HashLattice(x, y, z, seed) >> 8) * (1.0 / 16777215.0);
}
// Weight of an octave whose feature size is `cell` when one sample covers
// `footprint` (same units): 1 for features well above two samples, fading to
// 0 below one sample.
inline double OctaveWeight(double cell, double footprint) {
  const double ratio = cell / (footprint > 1e-12 ? footprint : 1e-12);
  if (ratio >= 4.0) return 1.0;
  if (ratio <= 1.0) return 0.0;
  return (ratio - 1.0) / 3.0;
}
}  // namespace noise_detail

// Value noise in [0, 1]: random values on the integer lattice, smoothly
// (C1, smoothstep) interpolated. Feature size is one lattice unit.
inline double ValueNoise2(double x, double y, uint32_t seed) {
  using namespace noise_detail;
  const int32_t ix = FastFloor(x), iy = FastFloor(y);
  const double fx = Smooth(x - ix), fy = Smooth(y - iy);
  const double v00 = LatticeValue(ix, iy, 0, seed);
  const double v10 = LatticeValue(ix + 1, iy, 0, seed);
  const double v01 = LatticeValue(ix, iy + 1, 0, seed);
  const double v11 = LatticeValue(ix + 1, iy + 1, 0, seed);
  return Mix(Mix(v00, v10, fx), Mix(v01, v11, fx), fy);
}
double ValueNoise3(double x, double y, double z, uint32_t seed);

// Fractal sum of `octaves` value-noise octaves (lacunarity 2, gain 0.5),
// normalised to [0, 1]. footprint: the size of the surface patch one render
// sample covers, in lattice units of the first octave; octaves whose
// features are smaller than about two footprints are faded to their mean
// (0.5) so that far textures do not alias into sparkle -- the cheap
// equivalent of a mip-map for procedural textures.
inline double Fbm2(double x, double y, int octaves, uint32_t seed, double footprint) {
  using namespace noise_detail;
  double sum = 0.0, norm = 0.0, amplitude = 1.0, frequency = 1.0;
  for (int o = 0; o < octaves; ++o) {
    const double w = OctaveWeight(1.0 / frequency, footprint);
    if (w <= 0.0) {
      // This and all finer octaves are below the footprint: they average to 0.5.
      const double rest = amplitude * (2.0 - 2.0 * std::ldexp(1.0, o - octaves));
      return (sum + 0.5 * rest) / (norm + rest);
    }
    const double n = ValueNoise2(x * frequency + 17.3 * o, y * frequency - 9.1 * o, seed + o);
    sum += amplitude * (w * n + (1.0 - w) * 0.5);
    norm += amplitude;
    amplitude *= 0.5;
    frequency *= 2.0;
  }
  return sum / norm;
}
double Fbm3(double x, double y, double z, int octaves, uint32_t seed, double footprint);

}  // namespace raven::sim
