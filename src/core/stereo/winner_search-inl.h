// The per-pixel winner search both matchers share (sad_kernels.cpp, sgm_kernels.cpp), and the lane
// minimum it ends with. A Highway per-target header: each foreach_target file includes it once per target,
// so its guard toggles with HWY_TARGET_TOGGLE instead of #pragma once.
#if defined(STM_STEREO_WINNER_SEARCH_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef STM_STEREO_WINNER_SEARCH_INL_H_
#undef STM_STEREO_WINNER_SEARCH_INL_H_
#else
#define STM_STEREO_WINNER_SEARCH_INL_H_
#endif

#include <hwy/highway.h>

#include <cstdint>

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace stereo {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The smallest lane of uint16 lanes. Highway's MinOfLanes on more than 8 reduces through 32-bit lanes
// (five shuffles and mins on the critical path of every SGM path step); halving to 8 lanes first lets it
// use SSE4's phminposuw, one instruction.
#if HWY_TARGET == HWY_SCALAR  // one lane: no halves
template <class D>
HWY_INLINE uint16_t MinU16(D, hn::Vec<D> v) {
  return hn::GetLane(v);
}
#else
template <class D>
HWY_INLINE uint16_t MinU16(D d, hn::Vec<D> v) {
  if constexpr (hn::MaxLanes(D()) > 8) {
    const hn::Half<D> h;
    return MinU16(h, hn::Min(hn::LowerHalf(h, v), hn::UpperHalf(h, v)));
  } else {
    return hn::GetLane(hn::MinOfLanes(d, v));
  }
}
#endif

#if HWY_ARCH_X86 && HWY_TARGET <= HWY_SSE4
// v's lanes reduced by Min to one 16-byte vector.
template <class D>
HWY_INLINE __m128i MinTo128(D d, hn::Vec<D> v) {
  if constexpr (hn::MaxLanes(D()) * sizeof(hn::TFromD<D>) > 16) {
    const hn::Half<D> h;
    return MinTo128(h, hn::Min(hn::LowerHalf(h, v), hn::UpperHalf(h, v)));
  } else {
    (void)d;
    return v.raw;
  }
}

// Lane 0 of x in every lane of a vector of D (uint8 or uint16 lanes, 16 bytes or more).
template <class D>
HWY_INLINE hn::Vec<D> BroadcastLane0(D, __m128i x) {
  constexpr size_t kBytes = hn::MaxLanes(D()) * sizeof(hn::TFromD<D>);
  constexpr bool kBytesLanes = sizeof(hn::TFromD<D>) == 1;
  static_assert(kBytes >= 16, "16-byte vectors or wider");
#if HWY_TARGET <= HWY_AVX3
  if constexpr (kBytes == 64) return hn::Vec<D>{kBytesLanes ? _mm512_broadcastb_epi8(x) : _mm512_broadcastw_epi16(x)};
#endif
#if HWY_TARGET <= HWY_AVX2
  if constexpr (kBytes == 32) return hn::Vec<D>{kBytesLanes ? _mm256_broadcastb_epi8(x) : _mm256_broadcastw_epi16(x)};
  if constexpr (kBytes == 16) return hn::Vec<D>{kBytesLanes ? _mm_broadcastb_epi8(x) : _mm_broadcastw_epi16(x)};
#else
  if constexpr (kBytes == 16)
    return hn::Vec<D>{kBytesLanes ? _mm_shuffle_epi8(x, _mm_setzero_si128())
                                  : _mm_unpacklo_epi64(_mm_shufflelo_epi16(x, 0), _mm_shufflelo_epi16(x, 0))};
#endif
}
#endif

// MinU16's minimum in every lane of a vector of D. On x86 it stays in vector registers: phminposuw
// leaves it in lane 0, and a broadcast from there is one instruction where MinOfLanes' broadcast, GetLane
// and Set take four, two of them through a general register (on the critical path of every winner search
// and path step).
template <class D>
HWY_INLINE hn::Vec<D> MinU16Broadcast(D d, hn::Vec<D> v) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_SSE4
  if constexpr (hn::MaxLanes(D()) >= 8) return BroadcastLane0(d, _mm_minpos_epu16(MinTo128(d, v)));
#endif
  return hn::Set(d, MinU16(d, v));
}

// The checks on a pixel's located winner best (the lowest d' at the minimum best_cost of its costs): a
// minimum on the edge of the range (or of the valid candidates, from first_valid) is out of range, no
// disparity rather than a clipped one (-1), and with a uniqueness_ratio (percent) the best must beat the
// second best outside +-1 by that margin (AcceptWinnerInRegisters, AcceptWinnerFromCosts).
HWY_INLINE bool WinnerInRange(int best, int num_disp, int first_valid) {
  return best > first_valid && best < num_disp - 1;
}

HWY_INLINE bool UniqueEnough(uint16_t best_cost, uint16_t second, int uniqueness_ratio) {
  return static_cast<int>(second) * 100 > static_cast<int>(best_cost) * (100 + uniqueness_ratio);
}

// Costs v of candidates j.. with best - 1 .. best + 1 at the top cost: what the second best is looked for
// in. (j - (best - 1)) < 3 in 16-bit arithmetic is the window, best >= 1. Every caller's vectors cover the
// range exactly (num_disp a multiple of the lanes), so no lane lies beyond it.
template <class D>
HWY_INLINE hn::Vec<D> OutsideWinner(D d, hn::Vec<D> v, int j, int best) {
  const auto lane = hn::Iota(d, static_cast<uint16_t>(j));
  const auto near = hn::Lt(hn::Sub(lane, hn::Set(d, static_cast<uint16_t>(best - 1))), hn::Set(d, uint16_t{3}));
  return hn::IfThenElse(near, hn::Set(d, uint16_t{0xFFFF}), v);
}

// The checks for costs held in K vectors v covering the range (candidates k n ..; those below first_valid
// already at the top cost): the second best in vectors instead of a scalar pass over the range, which
// doubled the semi-global mode's time with a uniqueness ratio (640x480, 64 disparities: 4.8 -> 10.5 ms,
// 3 paths).
template <int K, class D>
HWY_INLINE int AcceptWinnerInRegisters(D d, const hn::Vec<D>* v, int best, uint16_t best_cost, int num_disp,
                                       int first_valid, int uniqueness_ratio) {
  if (!WinnerInRange(best, num_disp, first_valid)) return -1;
  if (uniqueness_ratio > 0) {
    constexpr int n = static_cast<int>(hn::MaxLanes(D()));
    auto m = OutsideWinner(d, v[0], 0, best);
    for (int k = 1; k < K; ++k) m = hn::Min(m, OutsideWinner(d, v[k], k * n, best));
    if (!UniqueEnough(best_cost, MinU16(d, m), uniqueness_ratio)) return -1;
  }
  return best;
}

// The same for costs(j), a vector of candidates j.. (those below first_valid at the top cost), num_disp a
// multiple of the lanes.
template <class D, class Costs>
HWY_INLINE int AcceptWinnerFromCosts(D d, const Costs& costs, int best, uint16_t best_cost, int num_disp,
                                     int first_valid, int uniqueness_ratio) {
  if (!WinnerInRange(best, num_disp, first_valid)) return -1;
  if (uniqueness_ratio > 0) {
    const int n = static_cast<int>(hn::Lanes(d));
    auto m = hn::Set(d, uint16_t{0xFFFF});
    for (int j = (first_valid / n) * n; j < num_disp; j += n) m = hn::Min(m, OutsideWinner(d, costs(j), j, best));
    if (!UniqueEnough(best_cost, MinU16(d, m), uniqueness_ratio)) return -1;
  }
  return best;
}

// The lowest index at the minimum of K vectors of costs held in registers (v[k]: candidates k n to
// k n + n - 1; vmin: their lanes' minimum), and that minimum: FindWinner's search for costs that need no
// reload.
template <int K, class D>
HWY_INLINE int LowestAtMinimum(D d, const hn::Vec<D>* v, hn::Vec<D> vmin, uint16_t* min_cost) {
  constexpr int n = static_cast<int>(hn::MaxLanes(D()));
  const auto vbest = MinU16Broadcast(d, vmin);
  *min_cost = hn::GetLane(vbest);
  int best = -1;
  for (int k = K - 1; k >= 0; --k) {  // the first vector that holds the minimum wins
    const intptr_t i = hn::FindFirstTrue(d, hn::Eq(v[k], vbest));
    if (i >= 0) best = k * n + static_cast<int>(i);
  }
  return best;
}

// One pixel's winner among its num_disp costs s (d' order). vmin: the lanes' minimum over every vector of
// costs(j), the costs with candidates below first_valid (no right pixel) at 0xFFFF. Returns the lowest d'
// at the minimum if AcceptWinnerFromCosts accepts it, else -1. *best_cost: the minimum.
template <class D, class Costs>
HWY_INLINE int FindWinner(D d, hn::Vec<D> vmin, const Costs& costs, int num_disp, int first_valid, int uniqueness_ratio,
                          uint16_t* best_cost) {
  const int n = static_cast<int>(hn::Lanes(d));
  const auto vbest = MinU16Broadcast(d, vmin);
  *best_cost = hn::GetLane(vbest);
  int best = -1;
  for (int j = (first_valid / n) * n; j < num_disp && best < 0; j += n) {
    const intptr_t i = hn::FindFirstTrue(d, hn::Eq(costs(j), vbest));
    if (i >= 0) best = j + static_cast<int>(i);
  }
  return AcceptWinnerFromCosts(d, costs, best, *best_cost, num_disp, first_valid, uniqueness_ratio);
}

}  // namespace HWY_NAMESPACE
}  // namespace stereo
}  // namespace stm
HWY_AFTER_NAMESPACE();

#endif  // STM_STEREO_WINNER_SEARCH_INL_H_
