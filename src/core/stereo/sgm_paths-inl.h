// The semi-global matcher's path steps (sgm_kernels.cpp): the cost of a path through a pixel from its
// predecessor's, the lane minima they need, and the paths along a row held from pixel to pixel in memory
// or in registers. A Highway per-target header (see winner_search-inl.h).
#if defined(STM_STEREO_SGM_PATHS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef STM_STEREO_SGM_PATHS_INL_H_
#undef STM_STEREO_SGM_PATHS_INL_H_
#else
#define STM_STEREO_SGM_PATHS_INL_H_
#endif

#include <hwy/highway.h>

#include <cstdint>

#include "src/core/stereo/winner_search-inl.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace sgm {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using stereo::HWY_NAMESPACE::MinU16;

#if HWY_TARGET == HWY_SCALAR  // one lane: no halves
template <class D8>
HWY_INLINE uint8_t MinU8(D8, hn::Vec<D8> v) {
  return hn::GetLane(v);
}
template <class D8>
HWY_INLINE hn::Vec<D8> MinU8Broadcast(D8, hn::Vec<D8> v) {
  return v;
}
#else
// Each pair of uint8 lanes' minimum in the low byte of a uint16 lane (the high byte 0): the uint16
// minimum (phminposuw) then finds theirs, a shorter chain than widening the bytes first.
template <class D8>
HWY_INLINE hn::Vec<hn::Repartition<uint16_t, D8>> PairMinima(D8 d, hn::Vec<D8> v) {
  const hn::Repartition<uint16_t, D8> w;
  const auto pairs = hn::BitCast(w, hn::Min(v, hn::BitCast(d, hn::ShiftRight<8>(hn::BitCast(w, v)))));
  return hn::And(pairs, hn::Set(w, 0xFF));
}

// The smallest lane of uint8 lanes.
template <class D8>
HWY_INLINE uint8_t MinU8(D8 d, hn::Vec<D8> v) {
  return static_cast<uint8_t>(MinU16(hn::Repartition<uint16_t, D8>(), PairMinima(d, v)));
}

// MinU8's minimum in every lane (MinU16Broadcast's reason: it stays in vector registers on x86).
template <class D8>
HWY_INLINE hn::Vec<D8> MinU8Broadcast(D8 d, hn::Vec<D8> v) {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_SSE4
  if constexpr (hn::MaxLanes(D8()) >= 16) {
    const hn::Repartition<uint16_t, D8> w;
    return stereo::HWY_NAMESPACE::BroadcastLane0(d, _mm_minpos_epu16(stereo::HWY_NAMESPACE::MinTo128(w, PairMinima(d, v))));
  }
#endif
  return hn::Set(d, MinU8(d, v));
}
#endif

// First path step: no predecessor, the path cost is the pixel's cost. Returns its minimum in every lane.
template <class D8, class Nd>
HWY_INLINE hn::Vec<D8> StartPath(D8 d, const uint8_t* HWY_RESTRICT cost, Nd nd, uint8_t* HWY_RESTRICT out) {
  const int n = static_cast<int>(hn::Lanes(d));
  auto vmin = hn::Set(d, 0xFF);
  for (int j = 0; j < nd; j += n) {
    const auto c = hn::LoadU(d, cost + j);
    hn::StoreU(c, d, out + j);
    vmin = hn::Min(vmin, c);
  }
  return MinU8Broadcast(d, vmin);
}

// L(p, d) = C(p, d) + min(L(q, d), L(q, d +- 1) + P1, min_k L(q, k) + P2) - min_k L(q, k), with q the
// predecessor on the path. Subtracting the minimum bounds L by max C + P2, which StereoConfig::repair keeps
// within 8 bits: twice the lanes of 16-bit path costs, at no loss on the benchmark (mean bad-1.0 0.244
// against 0.243 with 16 bits and 8x the cost resolution). floor: min_k L(q, k) in every lane; returns
// min_k L(p, k) in every lane.
template <class D8, class Nd>
HWY_INLINE hn::Vec<D8> PathStep(D8 d, const uint8_t* HWY_RESTRICT cost, const uint8_t* prev, hn::Vec<D8> floor,
                                uint8_t p1, uint8_t p2, Nd nd, uint8_t* out) {
  const int n = static_cast<int>(hn::Lanes(d));
  const auto top = hn::Set(d, 0xFF);
  const auto vp1 = hn::Set(d, p1);
  const auto jump = hn::SaturatedAdd(floor, hn::Set(d, p2));
  const auto first_lane = hn::FirstN(d, 1);
  const auto last_lane = hn::Eq(hn::Iota(d, 0), hn::Set(d, static_cast<uint8_t>(n - 1)));
  auto vmin = top;
  for (int j = 0; j < nd; j += n) {
    // The neighbours d' -+ 1: the path arrays have readable values around each pixel's block, masked out at
    // the range's ends.
    auto lower = hn::LoadU(d, prev + j - 1);
    auto upper = hn::LoadU(d, prev + j + 1);
    if (j == 0) lower = hn::IfThenElse(first_lane, top, lower);
    if (j + n == nd) upper = hn::IfThenElse(last_lane, top, upper);
    const auto smooth = hn::Min(hn::LoadU(d, prev + j), hn::SaturatedAdd(hn::Min(lower, upper), vp1));
    const auto v = hn::SaturatedAdd(hn::Sub(hn::Min(smooth, jump), floor), hn::LoadU(d, cost + j));
    hn::StoreU(v, d, out + j);
    vmin = hn::Min(vmin, v);
  }
  return MinU8Broadcast(d, vmin);
}

// The path from the left or from the right, one PathStep after the other with the previous step read back
// from the array it was stored to.
template <class D8>
class MemoryChain {
 public:
  MemoryChain(D8 d, int nd, uint8_t p1) : d_(d), nd_(nd), p1_(p1), min_(hn::Zero(d)) {}
  void Start(const uint8_t* HWY_RESTRICT cost, uint8_t* out) {
    min_ = StartPath(d_, cost, nd_, out);
    last_ = out;
  }
  void Step(const uint8_t* HWY_RESTRICT cost, uint8_t p2, uint8_t* out) {
    min_ = PathStep(d_, cost, last_, min_, p1_, p2, nd_, out);
    last_ = out;
  }

 private:
  D8 d_;
  int nd_;
  uint8_t p1_;
  hn::Vec<D8> min_;  // the last step's minimum, in every lane
  const uint8_t* last_ = nullptr;
};

// In-register chains: fixed vector widths on SIMD targets (not the scalar one, whose lanes have no
// neighbours, nor scalable vectors, which cannot be held in an array).
#define STM_SGM_REGISTER_CHAIN (HWY_TARGET != HWY_SCALAR && !HWY_HAVE_SCALABLE)
#if STM_SGM_REGISTER_CHAIN
// Blocks kStart .. kStart + N - 1 of the 2N 16-byte blocks of lo then hi (N: D8's blocks).
template <int kStart, class D8>
HWY_INLINE hn::Vec<D8> BlockWindow(D8 d, hn::Vec<D8> hi, hn::Vec<D8> lo) {
  constexpr int kBlocks = static_cast<int>(hn::MaxLanes(D8())) / 16;
  static_assert(kStart > 0 || kBlocks == 1, "used for a window one block into lo, or starting at its last");
  if constexpr (kBlocks <= 1) {
    (void)d;
    return kStart == 0 ? lo : hi;
  } else if constexpr (kBlocks == 2) {
    static_assert(kStart == 1, "two blocks: the window from lo's second");
    return hn::ConcatLowerUpper(d, hi, lo);
  } else {
#if HWY_ARCH_X86 && HWY_TARGET <= HWY_AVX3
    static_assert(kBlocks == 4, "x86 vectors of uint8 hold at most 64 lanes");
    (void)d;
    return hn::Vec<D8>{_mm512_alignr_epi64(hi.raw, lo.raw, 2 * kStart)};
#endif
  }
}

// The lanes of the sequence before, v, after moved by one: lane i of the result is lane i - 1 of v (Up;
// lane 0: the last lane of `before`) or lane i + 1 (Down; the last lane: the first of `after`).
// Per block, CombineShiftRightBytes joins v's block with the block before it (Up) or after it (Down).
template <class D8>
HWY_INLINE hn::Vec<D8> LanesUp(D8 d, hn::Vec<D8> v, hn::Vec<D8> before) {
  constexpr int kBlocks = static_cast<int>(hn::MaxLanes(D8())) < 16 ? 1 : static_cast<int>(hn::MaxLanes(D8())) / 16;
  return hn::CombineShiftRightBytes<15>(d, v, BlockWindow<kBlocks - 1>(d, v, before));
}
template <class D8>
HWY_INLINE hn::Vec<D8> LanesDown(D8 d, hn::Vec<D8> v, hn::Vec<D8> after) {
  return hn::CombineShiftRightBytes<1>(d, BlockWindow<1>(d, after, v), v);
}

// The path from the left or from the right with its last step held in V registers. Reading that step back
// from memory, as MemoryChain does, loads each neighbour d' -+ 1 across two of the stores just made, which
// the CPU cannot forward: every step waited for its predecessor to reach L1 (a fifth of the aggregation's
// time on AVX2). The steps are PathStep's, and so are the values stored.
template <int V, class D8>
class RegisterChain {
 public:
  template <class Nd>
  RegisterChain(D8 d, Nd /*nd*/, uint8_t p1) : d_(d), p1_(hn::Set(d, p1)), min_(hn::Zero(d)) {}
  void Start(const uint8_t* HWY_RESTRICT cost, uint8_t* out) {
    auto vmin = hn::Set(d_, 0xFF);
    for (int v = 0; v < V; ++v) {
      last_[v] = hn::LoadU(d_, cost + v * kLanes);
      hn::StoreU(last_[v], d_, out + v * kLanes);
      vmin = hn::Min(vmin, last_[v]);
    }
    min_ = MinU8Broadcast(d_, vmin);
  }
  void Step(const uint8_t* HWY_RESTRICT cost, uint8_t p2, uint8_t* out) {
    const auto top = hn::Set(d_, 0xFF);
    const auto floor = min_;
    const auto jump = hn::SaturatedAdd(floor, hn::Set(d_, p2));
    hn::Vec<D8> next[V];
    auto vmin = top;
    for (int v = 0; v < V; ++v) {
      const auto lower = LanesUp(d_, last_[v], v == 0 ? top : last_[v - 1]);
      const auto upper = LanesDown(d_, last_[v], v + 1 == V ? top : last_[v + 1]);
      const auto smooth = hn::Min(last_[v], hn::SaturatedAdd(hn::Min(lower, upper), p1_));
      next[v] = hn::SaturatedAdd(hn::Sub(hn::Min(smooth, jump), floor), hn::LoadU(d_, cost + v * kLanes));
      hn::StoreU(next[v], d_, out + v * kLanes);
      vmin = hn::Min(vmin, next[v]);
    }
    for (int v = 0; v < V; ++v) last_[v] = next[v];
    min_ = MinU8Broadcast(d_, vmin);
  }

 private:
  static constexpr int kLanes = static_cast<int>(hn::MaxLanes(D8()));
  D8 d_;
  hn::Vec<D8> p1_;
  hn::Vec<D8> min_;  // the last step's minimum, in every lane
  hn::Vec<D8> last_[V];
};
#endif

}  // namespace HWY_NAMESPACE
}  // namespace sgm
}  // namespace stm
HWY_AFTER_NAMESPACE();

#endif  // STM_STEREO_SGM_PATHS_INL_H_
