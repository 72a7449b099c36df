// Compress (the lanes of a vector where a mask is set, first) for the core's Highway kernels. A Highway
// per-target header: each foreach_target file includes it once per target, so its guard toggles with
// HWY_TARGET_TOGGLE instead of #pragma once; the table below is plain code, guarded once.
//
// Why not hn::Compress: Highway 1.0.3 (Debian 12's) declares the index table of its 8- and 4-lane 32-bit
// Compress constexpr but not static, and GCC copies those 1 KB onto the stack at every call. With AVX2 the
// terrain's bucketing (three compresses a band and block) took 3.4 ms a 300k-point cloud against 1.0 with
// AVX-512's native compress (stm_terrain_benchmark --simd avx2, 2-core Xeon VM); this table is built once.
#ifndef STM_COMMON_COMPRESS_TABLE_H_
#define STM_COMMON_COMPRESS_TABLE_H_

#include <cstdint>

namespace stm {
namespace simd {

// By mask (bit k: lane k kept): the kept lanes' indices in order, then zeros.
struct CompressTable {
  alignas(64) int32_t lanes[256][8];
  CompressTable() {
    for (int m = 0; m < 256; ++m) {
      int n = 0;
      for (int k = 0; k < 8; ++k)
        if (m & (1 << k)) lanes[m][n++] = k;
      while (n < 8) lanes[m][n++] = 0;
    }
  }
};

inline const CompressTable& compressTable() {
  static const CompressTable table;
  return table;
}

}  // namespace simd
}  // namespace stm

#endif  // STM_COMMON_COMPRESS_TABLE_H_

#if defined(STM_COMMON_COMPRESS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef STM_COMMON_COMPRESS_INL_H_
#undef STM_COMMON_COMPRESS_INL_H_
#else
#define STM_COMMON_COMPRESS_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace simd {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// CompressLanes of several vectors by one mask, the mask's table row read once (the terrain's bucketing
// compresses a point's cell, height and variance together).
template <class D, size_t kN>
HWY_INLINE void CompressLanesOf(D d, hn::Mask<D> m, hn::Vec<D> (&v)[kN]) {
  if constexpr (sizeof(hn::TFromD<D>) == 4 && hn::MaxLanes(D()) >= 4 && hn::MaxLanes(D()) <= 8) {
    uint8_t bits[8] = {0};
    hn::StoreMaskBits(d, m, bits);
    const auto indices = hn::SetTableIndices(d, compressTable().lanes[bits[0]]);
    for (size_t k = 0; k < kN; ++k) v[k] = hn::TableLookupLanes(v[k], indices);
  } else {
    for (size_t k = 0; k < kN; ++k) v[k] = hn::Compress(v[k], m);
  }
}

// The lanes of v where m is set, first, as hn::Compress; 4 or 8 lanes of 32 bits through compressTable().
template <class D>
HWY_INLINE hn::Vec<D> CompressLanes(D d, hn::Vec<D> v, hn::Mask<D> m) {
  hn::Vec<D> one[1] = {v};
  CompressLanesOf(d, m, one);
  return one[0];
}

}  // namespace HWY_NAMESPACE
}  // namespace simd
}  // namespace stm
HWY_AFTER_NAMESPACE();

#endif  // STM_COMMON_COMPRESS_INL_H_
