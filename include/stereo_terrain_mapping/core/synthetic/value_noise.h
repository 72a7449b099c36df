// Seeded, non-periodic procedural texture: multi-octave 2-D value noise with an integer hash.
// Used as the ground's albedo so that stereo has texture everywhere and no repeating pattern to mismatch on.
#pragma once

#include <cstdint>

namespace stm {

class ValueNoise {
 public:
  explicit ValueNoise(uint32_t seed = 1) : seed_(seed) {}

  // Albedo in [0, 1] at a world position (metres). Octaves from 32 cm down to 1 cm wavelength: the finest
  // octave is still about two pixels wide at the far edge of the default view, so the texture stays
  // band-limited enough for sub-pixel matching.
  float albedo(double x, double y) const;

  // One octave: smooth (C1) interpolation of hashed lattice values in [-1, 1], lattice spacing 1.
  float octave(double x, double y, uint32_t octave_id) const;

 private:
  uint32_t seed_;
};

}  // namespace stm
