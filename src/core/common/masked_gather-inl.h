// Gathers that read memory only for the lanes of a mask, for the core's Highway kernels. A Highway
// per-target header: each foreach_target file includes it once per target, so its guard toggles with
// HWY_TARGET_TOGGLE instead of #pragma once.
//
// Why: the mapping's kernels wait on their gathers (the first of each holds about a third of their
// samples), and many of their lanes want nothing: a ray-cast vector marches on while fewer and fewer of
// its rays still march, the trilinear lookups' lanes at a brick's edge are one in eight, ICP's lanes whose
// point misses the model. A masked gather (AVX-512's and AVX2's) does not load the lanes left out; the
// plain gather, the only one Highway 1.0 has, loads every lane (those the kernels do not want at entry 0).
// The lanes left out are 0 with AVX-512 and AVX2 and entry 0's value elsewhere: the kernels must not use
// them (they never did). Measured on the 2-core EPYC VM (Zen 5), two mappings in one process frame by frame
// in turn: 7-Scenes frame time -1.8 to -2.6 % with AVX-512, -1.3 to -2.1 % with AVX2, poses bit-identical.
#if defined(STM_COMMON_MASKED_GATHER_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef STM_COMMON_MASKED_GATHER_INL_H_
#undef STM_COMMON_MASKED_GATHER_INL_H_
#else
#define STM_COMMON_MASKED_GATHER_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace simd {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The 32-bit values at byte offset index << kShift from base in the lanes of m (kShift 2: base[index]; 1: a
// word at every 16-bit entry); the others as above.
template <int kShift, class D>
HWY_INLINE hn::Vec<D> MaskedGather32(D d, const hn::TFromD<D>* base, hn::Vec<hn::RebindToSigned<D>> index,
                                     hn::Mask<D> m) {
  static_assert(sizeof(hn::TFromD<D>) == 4, "32-bit lanes");
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  if constexpr (hn::MaxLanes(D()) == 16) {
    if constexpr (hwy::IsFloat<hn::TFromD<D>>()) {
      return hn::Vec<D>{_mm512_mask_i32gather_ps(_mm512_setzero_ps(), m.raw, index.raw, base, 1 << kShift)};
    } else {
      return hn::Vec<D>{
          _mm512_mask_i32gather_epi32(_mm512_setzero_si512(), m.raw, index.raw, base, 1 << kShift)};
    }
  }
#elif HWY_TARGET == HWY_AVX2
  if constexpr (hn::MaxLanes(D()) == 8) {
    if constexpr (hwy::IsFloat<hn::TFromD<D>>()) {
      return hn::Vec<D>{_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base, index.raw, m.raw, 1 << kShift)};
    } else {
      return hn::Vec<D>{
          _mm256_mask_i32gather_epi32(_mm256_setzero_si256(), base, index.raw, m.raw, 1 << kShift)};
    }
  }
#endif
  const hn::RebindToSigned<D> di;
  return hn::GatherOffset(d, base, hn::ShiftLeft<kShift>(hn::IfThenElseZero(hn::RebindMask(di, m), index)));
}

}  // namespace HWY_NAMESPACE
}  // namespace simd
}  // namespace stm
HWY_AFTER_NAMESPACE();

#endif  // STM_COMMON_MASKED_GATHER_INL_H_
