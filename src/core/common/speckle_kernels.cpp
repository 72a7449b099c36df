// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/common/speckle_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "src/core/common/speckle_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace speckle {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// A mask's lanes as the low bits of a word (lane i: bit i).
template <class D, class M>
HWY_INLINE uint64_t MaskBits(D d, M m) {
  uint8_t bytes[8] = {0};
  hn::StoreMaskBits(d, m, bytes);
  uint64_t bits = 0;
  std::memcpy(&bits, bytes, sizeof bits);
  const size_t n = hn::Lanes(d);
  return n >= 64 ? bits : bits & ((uint64_t{1} << n) - 1);
}

void RowMasks(const float* v, const float* u, int cols, float max_diff, uint64_t* valid, uint64_t* linked,
              uint64_t* vertical) {
  // At most 64 lanes, so that a vector's bits never straddle two words (16 floats with AVX-512).
  const hn::CappedTag<float, 64> df;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto limit = hn::Set(df, max_diff);
  std::fill(valid, valid + maskWords(cols), 0);
  std::fill(linked, linked + maskWords(cols), 0);
  if (u) std::fill(vertical, vertical + maskWords(cols), 0);
  auto put = [](uint64_t* words, int x, uint64_t bits) { words[x / 64] |= bits << (x % 64); };
  auto scalar = [&](int i) {
    const uint64_t bit = uint64_t{1} << (i % 64);
    if (v[i] == v[i]) valid[i / 64] |= bit;
    if (i > 0 && std::fabs(v[i] - v[i - 1]) <= max_diff) linked[i / 64] |= bit;
    if (u && std::fabs(v[i] - u[i]) <= max_diff) vertical[i / 64] |= bit;
  };
  // The first vector's pixel 0 has no left neighbour: those pixels one by one, then whole vectors from x =
  // n on (n divides 64, so no vector's bits straddle two words), then the tail.
  int x = 0;
  for (; x < std::min(n, cols); ++x) scalar(x);
  for (; x + n <= cols; x += n) {
    const auto c = hn::LoadU(df, v + x), left = hn::LoadU(df, v + x - 1);
    put(valid, x, MaskBits(df, hn::Not(hn::IsNaN(c))));
    // NaN compares false: a missing pixel links to nothing.
    put(linked, x, MaskBits(df, hn::Le(hn::Abs(hn::Sub(c, left)), limit)));
    if (u) put(vertical, x, MaskBits(df, hn::Le(hn::Abs(hn::Sub(c, hn::LoadU(df, u + x))), limit)));
  }
  for (; x < cols; ++x) scalar(x);
}

}  // namespace HWY_NAMESPACE
}  // namespace speckle
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace speckle {

HWY_EXPORT(RowMasks);

void rowMasks(const float* v, const float* u, int cols, float max_diff, uint64_t* valid, uint64_t* linked,
              uint64_t* vertical) {
  HWY_DYNAMIC_DISPATCH(RowMasks)(v, u, cols, max_diff, valid, linked, vertical);
}

}  // namespace speckle
}  // namespace stm
#endif
