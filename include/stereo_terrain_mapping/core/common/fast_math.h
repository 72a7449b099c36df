// Inline helpers for hot loops. The portable x86-64 baseline (SSE2) has no rounding instruction, so
// std::floor becomes a library call of about 10 ns; these compile to a conversion and a compare.
#pragma once

namespace stm {

inline int fastFloor(double x) {
  const int i = static_cast<int>(x);
  return x < i ? i - 1 : i;
}

inline int fastFloor(float x) {
  const int i = static_cast<int>(x);
  return x < i ? i - 1 : i;
}

// Floor without a branch for |x| < 2^20 (a million voxels or pixels): shift into the positive range, where
// truncation is floor, and back. One conversion, no compare: the TSDF ray caster calls it three times a sample.
inline int fastFloorBounded(float x) {
  constexpr int kOffset = 1 << 20;
  return static_cast<int>(x + static_cast<float>(kOffset)) - kOffset;
}

}  // namespace stm
