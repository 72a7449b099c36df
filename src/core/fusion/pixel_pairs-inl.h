// Loading an interleaved x y z row as its even and odd pixels, for the fusion's kernels that take every
// second pixel (the frame's packing at ICP's step 2, icp_kernels.cpp) or 2x2 blocks (the vertex map's
// downsampling, fusion_kernels.cpp). A Highway per-target header: each foreach_target file includes it once
// per target, so its guard toggles with HWY_TARGET_TOGGLE instead of #pragma once.
#if defined(STM_FUSION_PIXEL_PAIRS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef STM_FUSION_PIXEL_PAIRS_INL_H_
#undef STM_FUSION_PIXEL_PAIRS_INL_H_
#else
#define STM_FUSION_PIXEL_PAIRS_INL_H_
#endif

#include <hwy/highway.h>

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace fusion_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

#if HWY_TARGET != HWY_SCALAR  // one lane has no neighbour to pair with
// Two vectors of pixels from `row` on (x y z interleaved): even[a] holds axis a of pixels 0, 2, 4, ...,
// odd[a] of pixels 1, 3, 5, ...
template <class D>
HWY_INLINE void LoadPixelPairs(D d, const float* row, hn::Vec<D> even[3], hn::Vec<D> odd[3]) {
  hn::Vec<D> lo[3], hi[3];
  hn::LoadInterleaved3(d, row, lo[0], lo[1], lo[2]);
  hn::LoadInterleaved3(d, row + 3 * hn::Lanes(d), hi[0], hi[1], hi[2]);
  for (int a = 0; a < 3; ++a) {
    even[a] = hn::ConcatEven(d, hi[a], lo[a]);
    odd[a] = hn::ConcatOdd(d, hi[a], lo[a]);
  }
}
#endif

}  // namespace HWY_NAMESPACE
}  // namespace fusion_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#endif  // STM_FUSION_PIXEL_PAIRS_INL_H_
