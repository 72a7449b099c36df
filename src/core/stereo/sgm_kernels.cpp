// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/stereo/sgm_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cstdlib>
#include <type_traits>

#include "src/core/stereo/column_sums-inl.h"
#include "src/core/stereo/sgm_kernels.h"
#include "src/core/stereo/sgm_paths-inl.h"
#include "src/core/stereo/winner_search-inl.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace sgm {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// 16 lanes of uint16 (fewer on SSE): every multiple of 16 disparities works on every target.
using D16 = hn::CappedTag<uint16_t, 16>;
constexpr uint16_t kTop = 0xFFFF;

void CensusRow(const uint8_t* const* rows, int width, int win_w, int win_h, int num_planes, uint16_t* const* planes) {
  const D16 d;
  const hn::Rebind<uint8_t, D16> d8;
  const int n = static_cast<int>(hn::Lanes(d));
  const int rw = win_w / 2, rh = win_h / 2;
  const uint8_t* centre_row = rows[rh] + rw;
  int x = 0;
  for (; x + n <= width; x += n) {
    const auto centre = hn::PromoteTo(d, hn::LoadU(d8, centre_row + x));
    int bit = 0;
    auto acc = hn::Zero(d);
    for (int dy = -rh; dy <= rh; ++dy)
      for (int dx = -rw; dx <= rw; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const auto nb = hn::PromoteTo(d, hn::LoadU(d8, rows[dy + rh] + rw + x + dx));
        acc = hn::Or(acc, hn::IfThenElseZero(hn::Lt(nb, centre), hn::Set(d, static_cast<uint16_t>(1u << (bit % 16)))));
        if (++bit % 16 == 0) {
          hn::StoreU(acc, d, planes[bit / 16 - 1] + x);
          acc = hn::Zero(d);
        }
      }
    if (bit % 16 != 0) hn::StoreU(acc, d, planes[num_planes - 1] + x);
  }
  for (; x < width; ++x) {  // the row's tail, narrower than a vector
    int bit = 0;
    uint16_t acc = 0;
    for (int dy = -rh; dy <= rh; ++dy)
      for (int dx = -rw; dx <= rw; ++dx) {
        if (dx == 0 && dy == 0) continue;
        if (rows[dy + rh][rw + x + dx] < centre_row[x]) acc = static_cast<uint16_t>(acc | (1u << (bit % 16)));
        if (++bit % 16 == 0) {
          planes[bit / 16 - 1][x] = acc;
          acc = 0;
        }
      }
    if (bit % 16 != 0) planes[num_planes - 1][x] = acc;
  }
}

void CensusCostRow(const uint16_t* const* left, const uint16_t* const* right, int num_planes, int width, int nd,
                   int base, uint8_t invalid_cost, uint8_t* cost) {
  const D16 d;
  const hn::Rebind<uint8_t, D16> d8;
  const int n = static_cast<int>(hn::Lanes(d));
  const auto invalid = hn::Set(d, invalid_cost);
  for (int x = 0; x < width; ++x) {
    uint8_t* c = cost + static_cast<size_t>(x) * nd;
    const int first_valid = std::max(0, base - x);
    const auto last_invalid = hn::Set(d, static_cast<uint16_t>(std::max(first_valid - 1, 0)));
    for (int j = 0; j < nd; j += n) {
      auto acc = hn::Zero(d);
      for (int k = 0; k < num_planes; ++k)
        acc = hn::Add(acc, hn::PopulationCount(hn::Xor(hn::LoadU(d, right[k] + x + j), hn::Set(d, left[k][x]))));
      if (first_valid > j)  // near the left edge: candidates whose right pixel is outside the image
        acc = hn::IfThenElse(hn::Gt(hn::Iota(d, static_cast<uint16_t>(j)), last_invalid), acc, invalid);
      hn::StoreU(hn::DemoteTo(d8, hn::BitCast(hn::RebindToSigned<D16>(), acc)), d8, c + j);  // at most 64 bits
    }
  }
}

// One pixel's costs from its window sums v (vector j of the range), shifted; invalid where d > x.
template <class D>
HWY_INLINE void StoreCosts(D d, hn::Vec<D> v, int j, int first_valid, hn::Vec<D> last_invalid, int shift,
                           hn::Vec<D> invalid, uint8_t* c) {
  const hn::Rebind<uint8_t, D> d8;
  v = hn::ShiftRightSame(v, shift);
  if (first_valid > j) v = hn::IfThenElse(hn::Gt(hn::Iota(d, static_cast<uint16_t>(j)), last_invalid), v, invalid);
  // Saturating (the signed view is exact: window sums stay below 2^15); the shift keeps it in 8 bits already.
  hn::StoreU(hn::DemoteTo(d8, hn::BitCast(hn::RebindToSigned<D>(), v)), d8, c + j);
}

template <class D>
void SadCostRowT(D d, uint16_t* colsum, const sad::RowUpdate& u, int width, int nd, int radius, int base, int shift,
                 uint8_t invalid_cost, uint8_t* cost) {
  const int n = static_cast<int>(hn::Lanes(d));
  for (int x = 0; x < width; ++x)
    sad::HWY_NAMESPACE::UpdateColumn(d, u.add_left, u.add_right, u.sub_left, u.sub_right, x, nd,
                                     colsum + static_cast<size_t>(x) * nd);
  const auto invalid = hn::Set(d, invalid_cost);
  auto column = [&](int c) { return colsum + static_cast<size_t>(std::clamp(c, 0, width - 1)) * nd; };
  HWY_ALIGN uint16_t buf[256];
  std::fill(buf, buf + nd, 0);
  for (int k = -radius; k <= radius; ++k)
    for (int j = 0; j < nd; j += n) hn::Store(hn::Add(hn::Load(d, buf + j), hn::LoadU(d, column(k) + j)), d, buf + j);
  for (int x = 0; x < width; ++x) {
    if (x > 0)
      for (int j = 0; j < nd; j += n)
        hn::Store(hn::Sub(hn::Add(hn::Load(d, buf + j), hn::LoadU(d, column(x + radius) + j)),
                          hn::LoadU(d, column(x - radius - 1) + j)),
                  d, buf + j);
    const int first_valid = std::max(0, base - x);
    const auto last_invalid = hn::Set(d, static_cast<uint16_t>(std::max(first_valid - 1, 0)));
    uint8_t* c = cost + static_cast<size_t>(x) * nd;
    for (int j = 0; j < nd; j += n) StoreCosts(d, hn::Load(d, buf + j), j, first_valid, last_invalid, shift, invalid, c);
  }
}

#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
// SadCostRowT for a range of K vectors, the window's sums in registers and each column updated as it
// enters the window: one pass over the column sums instead of an update pass and a window pass, and no
// store-to-load round trip of the window sums from one pixel to the next. (Splitting 8 vectors into two
// passes of 4, which AVX2 holds without spilling, took 10 % longer.)
template <int K, class D>
void SadCostRowRegisters(D d, uint16_t* colsum, const sad::RowUpdate& u, int width, int radius, int base, int shift,
                         uint8_t invalid_cost, uint8_t* cost) {
  constexpr int n = static_cast<int>(hn::MaxLanes(D()));
  constexpr int nd = K * n;
  const auto invalid = hn::Set(d, invalid_cost);
  auto column = [&](int c) { return colsum + static_cast<size_t>(std::clamp(c, 0, width - 1)) * nd; };
  hn::Vec<D> win[K], add[K];
  // The first window's columns (the left border replicates column 0) get this row first.
  for (int c = 0; c <= std::min(radius, width - 1); ++c) {
    sad::HWY_NAMESPACE::UpdateColumnRegisters<K>(d, u, c, column(c), add);
  }
  for (int k = 0; k < K; ++k) win[k] = hn::Zero(d);
  for (int c = -radius; c <= radius; ++c)
    for (int k = 0; k < K; ++k) win[k] = hn::Add(win[k], hn::LoadU(d, column(c) + k * n));
  for (int x = 0; x < width; ++x) {
    if (x > 0) {
      const int c = x + radius;
      if (c <= width - 1) {
        sad::HWY_NAMESPACE::UpdateColumnRegisters<K>(d, u, c, column(c), add);
      } else {  // the right border replicates the last column
        for (int k = 0; k < K; ++k) add[k] = hn::LoadU(d, column(width - 1) + k * n);
      }
      const uint16_t* sub = column(x - radius - 1);
      for (int k = 0; k < K; ++k) win[k] = hn::Sub(hn::Add(win[k], add[k]), hn::LoadU(d, sub + k * n));
    }
    const int first_valid = std::max(0, base - x);
    const auto last_invalid = hn::Set(d, static_cast<uint16_t>(std::max(first_valid - 1, 0)));
    uint8_t* c = cost + static_cast<size_t>(x) * nd;
    for (int k = 0; k < K; ++k) StoreCosts(d, win[k], k * n, first_valid, last_invalid, shift, invalid, c);
  }
}
#endif

// SadCostRowRegisters for ranges of 1 to 8 vectors, else SadCostRowT.
template <class D>
void SadCostRowOf(D d, uint16_t* colsum, const sad::RowUpdate& u, int width, int nd, int radius, int base, int shift,
                  uint8_t invalid_cost, uint8_t* cost) {
#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
  switch (nd / static_cast<int>(hn::MaxLanes(D()))) {
#define STM_SGM_COST_REGISTERS(K) \
  case K:                         \
    return SadCostRowRegisters<K>(d, colsum, u, width, radius, base, shift, invalid_cost, cost);
    STM_SGM_COST_REGISTERS(1)
    STM_SGM_COST_REGISTERS(2)
    STM_SGM_COST_REGISTERS(3)
    STM_SGM_COST_REGISTERS(4)
    STM_SGM_COST_REGISTERS(5)
    STM_SGM_COST_REGISTERS(6)
    STM_SGM_COST_REGISTERS(7)
    STM_SGM_COST_REGISTERS(8)
#undef STM_SGM_COST_REGISTERS
    default: break;
  }
#endif
  SadCostRowT(d, colsum, u, width, nd, radius, base, shift, invalid_cost, cost);
}

// 32 lanes where the CPU has them (AVX-512) and the range is a multiple of 32, else 16.
void SadCostRow(uint16_t* colsum, const sad::RowUpdate& u, int width, int nd, int radius, int base, int shift,
                uint8_t invalid_cost, uint8_t* cost) {
  using D32 = hn::CappedTag<uint16_t, 32>;
  if (nd % static_cast<int>(hn::Lanes(D32())) == 0)
    SadCostRowOf(D32(), colsum, u, width, nd, radius, base, shift, invalid_cost, cost);
  else
    SadCostRowOf(D16(), colsum, u, width, nd, radius, base, shift, invalid_cost, cost);
}

using stereo::HWY_NAMESPACE::FindWinner;

// The right-reference winners at x + j.. (Winners in sgm_kernels.h) updated by the left pixel x's costs v
// of candidates j..
template <class D>
HWY_INLINE void UpdateRightWinners(D d, hn::Vec<D> v, int x, int j, const Winners& out) {
  const size_t at = (x % kRightBuffers) * out.right_stride + x + j;
  const auto rc = hn::LoadU(d, out.right_cost + at);
  const auto better = hn::Lt(v, rc);
  hn::StoreU(hn::IfThenElse(better, v, rc), d, out.right_cost + at);
  hn::StoreU(hn::IfThenElse(better, hn::Iota(d, static_cast<uint16_t>(j)), hn::LoadU(d, out.right_index + at)), d,
             out.right_index + at);
}

// Costs v of candidates j.. with those below first_valid (no right pixel) at the top cost, which never wins.
template <class D>
HWY_INLINE hn::Vec<D> WithRightPixel(D d, hn::Vec<D> v, int j, int first_valid) {
  if (first_valid <= j) return v;
  const auto first = hn::Set(d, static_cast<uint16_t>(std::min(first_valid, 0xFFFF)));
  return hn::IfThenElse(hn::Lt(hn::Iota(d, static_cast<uint16_t>(j)), first), hn::Set(d, kTop), v);
}

// The winner of one pixel over its summed costs s, into `out` (Winners in sgm_kernels.h).
template <class D>
HWY_INLINE void SelectPixel(D d, const uint16_t* s, int x, const SelectParams& p, const Winners& out) {
  const int n = static_cast<int>(hn::Lanes(d));
  const int nd = p.num_disp;
  const auto top = hn::Set(d, kTop);
  const int first_valid = std::max(0, p.base - x);
  auto costs = [&](int j) { return WithRightPixel(d, hn::LoadU(d, s + j), j, first_valid); };
  auto vmin = top;
  for (int j = 0; j < nd; j += n) vmin = hn::Min(vmin, costs(j));
  uint16_t best_cost = 0;
  const int best = FindWinner(d, vmin, costs, nd, first_valid, p.uniquenessAt(x), &best_cost);
  const bool ok = best >= 0;
  out.best_index[x] = ok ? best : -1;
  out.minus[x] = ok ? s[best - 1] : 0;
  out.centre[x] = best_cost;
  out.plus[x] = ok ? s[best + 1] : 0;
  if (out.right_cost && x < p.right_until) {
    // Right-reference winner of every right pixel x + d' - base this left pixel can match: invalid
    // candidates are the top cost and never win.
    for (int j = 0; j < nd; j += n) UpdateRightWinners(d, costs(j), x, j, out);
  }
}

#if HWY_TARGET != HWY_SCALAR
// One vector of uint8 candidates from j on: carried (may be null) + the blocks in src, widened to 16 bits
// in two halves (DS: the uint16 tag of half D8's lanes).
template <class D8, class DS>
HWY_INLINE void SumVector(D8 d, DS ds, const uint8_t* const* src, int num_src, const uint16_t* carried, int j,
                          hn::Vec<DS>* lo, hn::Vec<DS>* hi) {
  const hn::Half<D8> h;
  const int nh = static_cast<int>(hn::Lanes(d)) / 2;
  *lo = carried ? hn::LoadU(ds, carried + j) : hn::Zero(ds);
  *hi = carried ? hn::LoadU(ds, carried + j + nh) : hn::Zero(ds);
  for (int k = 0; k < num_src; ++k) {
    const auto v = hn::LoadU(d, src[k] + j);
    *lo = hn::Add(*lo, hn::PromoteTo(ds, hn::LowerHalf(h, v)));
    *hi = hn::Add(*hi, hn::PromoteTo(ds, hn::UpperHalf(h, v)));
  }
}
#endif

// summed[d'] = carried (may be null) + the uint8 blocks in src, widened to 16 bits.
template <class D8, class Nd>
HWY_INLINE void SumBlocks(D8 d, const uint8_t* const* src, int num_src, const uint16_t* carried, Nd nd,
                          uint16_t* summed) {
#if HWY_TARGET == HWY_SCALAR
  (void)d;
  for (int j = 0; j < nd; ++j) {
    int v = carried ? carried[j] : 0;
    for (int k = 0; k < num_src; ++k) v += src[k][j];
    summed[j] = static_cast<uint16_t>(v);
  }
#else
  const hn::Rebind<uint16_t, hn::Half<D8>> w;
  const int n = static_cast<int>(hn::Lanes(d)), nh = n / 2;
  for (int j = 0; j < nd; j += n) {
    hn::Vec<decltype(w)> lo, hi;
    SumVector(d, w, src, num_src, carried, j, &lo, &hi);
    hn::StoreU(lo, w, summed + j);
    hn::StoreU(hi, w, summed + j + nh);
  }
#endif
}

#if HWY_TARGET != HWY_SCALAR
// SumBlocks and SelectPixel for a range of V8 vectors of uint8: the sums stay in registers for the winner
// search, the uniqueness test and the right winners' update (SelectPixel reloads them from `total`, which
// is still written for the sub-pixel fit). DS: the uint16 tag of half D8's lanes.
template <int V8, class D8, class DS>
HWY_INLINE void SumSelect(D8 d, DS ds, const uint8_t* const* src, int ns, const uint16_t* carried, int x,
                          const SelectParams& p, bool right, uint16_t* total, const Winners& out) {
  constexpr int n8 = static_cast<int>(hn::MaxLanes(D8())), nh = n8 / 2;
  static_assert(static_cast<int>(hn::MaxLanes(DS())) == nh, "DS holds half of D8's lanes");
  hn::Vec<DS> sum[2 * V8];
  for (int v = 0; v < V8; ++v) {
    SumVector(d, ds, src, ns, carried, v * n8, &sum[2 * v], &sum[2 * v + 1]);
    hn::StoreU(sum[2 * v], ds, total + v * n8);
    hn::StoreU(sum[2 * v + 1], ds, total + v * n8 + nh);
  }
  // Left of base, the candidates below first_valid have no right pixel, as in SelectPixel.
  const int first_valid = std::max(0, p.base - x);
  for (int k = 0; k < 2 * V8 && k * nh < first_valid; ++k) sum[k] = WithRightPixel(ds, sum[k], k * nh, first_valid);
  if (right)
    for (int k = 0; k < 2 * V8; ++k) UpdateRightWinners(ds, sum[k], x, k * nh, out);
  auto vmin = sum[0];
  for (int k = 1; k < 2 * V8; ++k) vmin = hn::Min(vmin, sum[k]);
  uint16_t best_cost = 0;
  int best = stereo::HWY_NAMESPACE::LowestAtMinimum<2 * V8>(ds, sum, vmin, &best_cost);
  best = stereo::HWY_NAMESPACE::AcceptWinnerInRegisters<2 * V8>(ds, sum, best, best_cost, p.num_disp, first_valid,
                                                                 p.uniquenessAt(x));
  const bool ok = best >= 0;
  out.best_index[x] = ok ? best : -1;
  out.minus[x] = ok ? total[best - 1] : 0;
  out.centre[x] = best_cost;
  out.plus[x] = ok ? total[best + 1] : 0;
}
#endif

// The paths of one row. A forward sweep steps the paths from the previous row and the path from the left,
// a backward sweep the path from the right, and sums, selects or stores in the same pixel block while it is
// in L1: separate sum and select passes streamed the path rows through L2 again (a third of the time).
// Nd: the range, an int or a std::integral_constant (a range of 1 to 4 vectors: loops the compiler
// unrolls, and the paths from the left and from the right in registers).
template <class D8, class Nd>
void AggregateRowT(D8 d, const RowIO& io, int width, Nd nd, const Penalties& pen, const SelectParams& sel,
                   const Winners& out) {
  // The sums' winner search as wide as the path steps: 32 lanes of uint16 beside 64 of uint8 (AVX-512).
  using DSum = std::conditional_t<(hn::MaxLanes(D8()) >= 64), hn::CappedTag<uint16_t, 32>, D16>;
  const DSum d16;
  constexpr int kMax = 256 + 2 * 32;  // StereoConfig caps the range at 256
  HWY_ALIGN uint8_t buf[2][kMax];
  HWY_ALIGN uint16_t total[256];
  uint8_t* side[2] = {buf[0] + 32, buf[1] + 32};  // the path from the right at x + 1 and x
  auto at = [nd](auto* a, int x) { return a + static_cast<size_t>(x) * nd; };
  constexpr int kStep[3] = {0, -1, 1};  // predecessor column: straight, from the left, from the right
  // vertical and finish are forced inline: GCC made them calls, with a vzeroupper each, on every pixel.
  auto vertical = [&](int x) __attribute__((always_inline)) {
    const uint8_t* c = at(io.cost, x);
    for (int k = 0; k < 3; ++k) {
      if (!(io.vertical_mask & (1 << k))) continue;
      const int q = x + kStep[k];
      uint8_t* o = at(io.cur[k], x);
      if (!io.prev_image || q < 0 || q >= width) {
        io.cur_min[k][x] = hn::GetLane(StartPath(d, c, nd, o));
        continue;
      }
      const uint8_t p2 = pen.p2_lut[std::abs(static_cast<int>(io.image[x]) - io.prev_image[q])];
      io.cur_min[k][x] =
          hn::GetLane(PathStep(d, c, at(io.prev[k], q), hn::Set(d, io.prev_min[k][q]), pen.p1_vertical, p2, nd, o));
    }
  };
  // The blocks summed at x: the vertical paths, then the caller's extra ones.
  const uint8_t* src[6];
  auto verticals = [&](int x) {
    int ns = 0;
    for (int k = 0; k < 3; ++k)
      if (io.vertical_mask & (1 << k)) src[ns++] = at(io.cur[k], x);
    if (io.carried8) src[ns++] = at(io.carried8, x);
    return ns;
  };
  auto finish = [&](int x, int ns) __attribute__((always_inline)) {
    // Pixels the matcher reports nothing for need no sum and no winner, unless the left-right check
    // reads their costs.
    const bool right = out.right_cost && x < sel.right_until;
    if (x < sel.emit_from && !io.store16 && !right) {
      out.best_index[x] = -1;
      return;
    }
    const uint16_t* carried = io.carried16 ? at(io.carried16, x) : nullptr;
#if HWY_TARGET != HWY_SCALAR
    if constexpr (hn::MaxLanes(D8()) == 2 * hn::MaxLanes(DSum())) {
      if (!io.store16) {
        switch (nd / static_cast<int>(hn::MaxLanes(D8()))) {
          case 1: return SumSelect<1>(d, d16, src, ns, carried, x, sel, right, total, out);
          case 2: return SumSelect<2>(d, d16, src, ns, carried, x, sel, right, total, out);
          case 3: return SumSelect<3>(d, d16, src, ns, carried, x, sel, right, total, out);
          case 4: return SumSelect<4>(d, d16, src, ns, carried, x, sel, right, total, out);
          default: break;
        }
      }
    }
#endif
    uint16_t* s = io.store16 ? at(io.store16, x) : total;
    SumBlocks(d, src, ns, carried, nd, s);
    if (!io.store16) SelectPixel(d16, total, x, sel, out);
  };
  if (io.state_only || !io.horizontal) {
    for (int x = 0; x < width; ++x) vertical(x);
    if (io.state_only) return;
    for (int x = 0; x < width; ++x) finish(x, verticals(x));
    return;
  }
  // The path from the left is one chain: each step waits for the previous step's minimum (a reduction
  // across the lanes). The vertical paths, independent from pixel to pixel, run in the same loop and fill
  // that wait.
  auto sweeps = [&](auto chain) {
    auto p2 = [&](int x, int q) { return pen.p2_lut[std::abs(static_cast<int>(io.image[x]) - io.image[q])]; };
    vertical(0);
    chain.Start(io.cost, io.from_left);
    for (int x = 1; x < width; ++x) {
      vertical(x);
      chain.Step(at(io.cost, x), p2(x, x - 1), at(io.from_left, x));
    }
    for (int x = width - 1; x >= 0; --x) {
      const uint8_t* c = at(io.cost, x);
      if (x == width - 1) chain.Start(c, side[1]);
      else chain.Step(c, p2(x, x + 1), side[1]);
      int ns = verticals(x);
      src[ns++] = at(io.from_left, x);
      src[ns++] = side[1];
      finish(x, ns);
      std::swap(side[0], side[1]);  // MemoryChain reads the last step from side[0]
    }
  };
  if constexpr (std::is_same_v<Nd, int>) {
    sweeps(MemoryChain<D8>(d, nd, pen.p1));
  } else {
#if STM_SGM_REGISTER_CHAIN
    sweeps(RegisterChain<Nd::value / static_cast<int>(hn::MaxLanes(D8())), D8>(d, nd, pen.p1));
#endif
  }
}

// AggregateRowT with the range as a constant where it is 1 to 4 vectors.
template <class D8>
void AggregateRowOf(D8 d, const RowIO& io, int width, int nd, const Penalties& pen, const SelectParams& sel,
                    const Winners& out) {
#if STM_SGM_REGISTER_CHAIN
  constexpr int n = static_cast<int>(hn::MaxLanes(D8()));
  switch (nd / n) {
#define STM_SGM_VECTORS(K) \
  case K:                  \
    return AggregateRowT(d, io, width, std::integral_constant<int, K * n>(), pen, sel, out);
    STM_SGM_VECTORS(1)
    STM_SGM_VECTORS(2)
    STM_SGM_VECTORS(3)
    STM_SGM_VECTORS(4)
#undef STM_SGM_VECTORS
    default: break;
  }
#endif
  AggregateRowT(d, io, width, nd, pen, sel, out);
}

// mergeRightWinners (sgm_kernels.h), a vector of entries at a time; the tail one entry at a time.
void MergeRightWinners(uint16_t* right_cost, uint16_t* right_index, size_t stride, size_t count, bool from_right) {
  auto merge = [&](auto d, size_t i) {
    auto cost = hn::LoadU(d, right_cost + i);
    auto index = hn::LoadU(d, right_index + i);
    for (int k = 1; k < kRightBuffers; ++k) {
      const auto c = hn::LoadU(d, right_cost + k * stride + i);
      const auto j = hn::LoadU(d, right_index + k * stride + i);
      const auto tie = hn::And(hn::Eq(c, cost), from_right ? hn::Lt(j, index) : hn::Gt(j, index));
      const auto take = hn::Or(hn::Lt(c, cost), tie);
      cost = hn::IfThenElse(take, c, cost);
      index = hn::IfThenElse(take, j, index);
    }
    hn::StoreU(cost, d, right_cost + i);
    hn::StoreU(index, d, right_index + i);
  };
  const hn::ScalableTag<uint16_t> d;
  const size_t n = hn::Lanes(d);
  size_t i = 0;
  for (; i + n <= count; i += n) merge(d, i);
  for (; i < count; ++i) merge(hn::CappedTag<uint16_t, 1>(), i);
}

// 64 lanes of uint8 where the range is a multiple of 64 and the CPU has them (AVX-512), else 32 where it
// is a multiple of 32 (96: the usual ones), else 16 (any multiple of 16 disparities).
void AggregateRow(const RowIO& io, int width, int nd, const Penalties& pen, const SelectParams& sel,
                  const Winners& out) {
  using D8x64 = hn::CappedTag<uint8_t, 64>;
  using D8x32 = hn::CappedTag<uint8_t, 32>;
  using D8x16 = hn::CappedTag<uint8_t, 16>;
  if (nd % static_cast<int>(hn::Lanes(D8x64())) == 0) AggregateRowOf(D8x64(), io, width, nd, pen, sel, out);
  else if (nd % static_cast<int>(hn::Lanes(D8x32())) == 0) AggregateRowOf(D8x32(), io, width, nd, pen, sel, out);
  else AggregateRowOf(D8x16(), io, width, nd, pen, sel, out);
}

}  // namespace HWY_NAMESPACE
}  // namespace sgm
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace sgm {

HWY_EXPORT(CensusRow);
HWY_EXPORT(CensusCostRow);
HWY_EXPORT(AggregateRow);
HWY_EXPORT(SadCostRow);
HWY_EXPORT(MergeRightWinners);

void sadCostRow(uint16_t* colsum, const sad::RowUpdate& update, int width, int num_disp, int radius, int base,
                int shift, uint8_t invalid_cost, uint8_t* cost) {
  HWY_DYNAMIC_DISPATCH(SadCostRow)(colsum, update, width, num_disp, radius, base, shift, invalid_cost, cost);
}

void censusRow(const uint8_t* const* rows, int width, int win_w, int win_h, int num_planes, uint16_t* const* planes) {
  HWY_DYNAMIC_DISPATCH(CensusRow)(rows, width, win_w, win_h, num_planes, planes);
}

void censusCostRow(const uint16_t* const* left, const uint16_t* const* right_padded, int num_planes, int width,
                   int num_disp, int base, uint8_t invalid_cost, uint8_t* cost) {
  HWY_DYNAMIC_DISPATCH(CensusCostRow)(left, right_padded, num_planes, width, num_disp, base, invalid_cost, cost);
}

void aggregateRow(const RowIO& io, int width, int num_disp, const Penalties& pen, const SelectParams& select,
                  const Winners& out) {
  HWY_DYNAMIC_DISPATCH(AggregateRow)(io, width, num_disp, pen, select, out);
}

void mergeRightWinners(uint16_t* right_cost, uint16_t* right_index, size_t stride, size_t count, bool from_right) {
  HWY_DYNAMIC_DISPATCH(MergeRightWinners)(right_cost, right_index, stride, count, from_right);
}

}  // namespace sgm
}  // namespace stm
#endif
