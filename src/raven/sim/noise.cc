#include "raven/sim/noise.h"

#include <cmath>

namespace raven::sim {
using namespace noise_detail;

uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

double GaussianSource::Next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // u1 in (0, 1] so that log() is finite.
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * M_PI * u2;
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

double ValueNoise3(double x, double y, double z, uint32_t seed) {
  const int32_t ix = FastFloor(x), iy = FastFloor(y), iz = FastFloor(z);
  const double fx = Smooth(x - ix), fy = Smooth(y - iy), fz = Smooth(z - iz);
  double plane[2];
  for (int k = 0; k < 2; ++k) {
    const double v00 = LatticeValue(ix, iy, iz + k, seed);
    const double v10 = LatticeValue(ix + 1, iy, iz + k, seed);
    const double v01 = LatticeValue(ix, iy + 1, iz + k, seed);
    const double v11 = LatticeValue(ix + 1, iy + 1, iz + k, seed);
    plane[k] = Mix(Mix(v00, v10, fx), Mix(v01, v11, fx), fy);
  }
  return Mix(plane[0], plane[1], fz);
}

double Fbm3(double x, double y, double z, int octaves, uint32_t seed, double footprint) {
  double sum = 0.0, norm = 0.0, amplitude = 1.0, frequency = 1.0;
  for (int o = 0; o < octaves; ++o) {
    const double w = OctaveWeight(1.0 / frequency, footprint);
    if (w <= 0.0) {
      double rest = 0.0;
      for (int r = o; r < octaves; ++r, amplitude *= 0.5) rest += amplitude;
      sum += 0.5 * rest;
      norm += rest;
      break;
    }
    const double n = ValueNoise3(x * frequency + 17.3 * o, y * frequency - 9.1 * o,
                                 z * frequency + 3.7 * o, seed + o);
    sum += amplitude * (w * n + (1.0 - w) * 0.5);
    norm += amplitude;
    amplitude *= 0.5;
    frequency *= 2.0;
  }
  return sum / norm;
}

}  // namespace raven::sim
