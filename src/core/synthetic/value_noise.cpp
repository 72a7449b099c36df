#include "stereo_terrain_mapping/core/synthetic/value_noise.h"

#include <cmath>

#include "stereo_terrain_mapping/core/common/fast_math.h"

namespace stm {
namespace {

// A 32-bit integer mix (lowbias32 by Chris Wellons' hash prospector): cheap and without visible lattice.
inline uint32_t mix(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

inline float lattice(int32_t ix, int32_t iy, uint32_t salt) {
  const uint32_t h = mix(static_cast<uint32_t>(ix) * 0x9E3779B1U ^ mix(static_cast<uint32_t>(iy) + salt));
  return static_cast<float>(h) * (2.0f / 4294967295.0f) - 1.0f;
}

inline double smooth(double t) { return t * t * (3.0 - 2.0 * t); }

}  // namespace

float ValueNoise::octave(double x, double y, uint32_t octave_id) const {
  const int32_t ix = fastFloor(x), iy = fastFloor(y);
  const double tx = smooth(x - ix), ty = smooth(y - iy);
  const uint32_t salt = seed_ * 0x85EBCA77U + octave_id * 0xC2B2AE3DU;
  const float v00 = lattice(ix, iy, salt), v10 = lattice(ix + 1, iy, salt);
  const float v01 = lattice(ix, iy + 1, salt), v11 = lattice(ix + 1, iy + 1, salt);
  const double a = v00 + (v10 - v00) * tx;
  const double b = v01 + (v11 - v01) * tx;
  return static_cast<float>(a + (b - a) * ty);
}

float ValueNoise::albedo(double x, double y) const {
  // Wavelengths 32, 8, 4, 2, 1 cm; amplitudes chosen so that the matchable mid frequencies dominate.
  static constexpr double kWavelength[] = {0.32, 0.08, 0.04, 0.02, 0.01};
  static constexpr double kAmplitude[] = {0.30, 0.45, 0.40, 0.30, 0.18};
  // Each octave is also rotated (by 0.5 rad more than the last) so that lattice axes do not line up.
  static const double kCos[] = {1.0, std::cos(0.5), std::cos(1.0), std::cos(1.5), std::cos(2.0)};
  static const double kSin[] = {0.0, std::sin(0.5), std::sin(1.0), std::sin(1.5), std::sin(2.0)};
  double sum = 0.0;
  for (uint32_t k = 0; k < 5; ++k) {
    const double c = kCos[k], s = kSin[k];
    const double u = (c * x - s * y) / kWavelength[k], v = (s * x + c * y) / kWavelength[k];
    sum += kAmplitude[k] * octave(u, v, k);
  }
  const double a = 0.5 + 0.5 * sum / 1.2;
  return static_cast<float>(a < 0.03 ? 0.03 : (a > 1.0 ? 1.0 : a));
}

}  // namespace stm
