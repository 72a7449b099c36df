// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/terrain/cost_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <cstdint>

#include "src/core/terrain/cost_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace cost_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// The difference along one axis, as cost_map.cpp's scalar axisDiff: central where both ends are known,
// one-sided next to an unknown one, zero when neither is.
template <class DF, class V>
HWY_INLINE V AxisDiff(DF df, V prev, V centre, V next, const EdgeTerms& t) {
  const auto p = hn::Eq(prev, prev), n = hn::Eq(next, next);
  const auto one = hn::Set(df, t.one);
  const auto one_sided = hn::IfThenElse(n, hn::Mul(hn::Sub(next, centre), one),
                                        hn::IfThenElseZero(p, hn::Mul(hn::Sub(centre, prev), one)));
  return hn::IfThenElse(hn::And(p, n), hn::Mul(hn::Sub(next, prev), hn::Set(df, t.half)), one_sided);
}

int EdgeCostInterior(const float* row, const float* up, const float* down, const float* up_k, const float* down_k,
                     int k, int x0, int x1, const EdgeTerms& t, float* out) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df));
  int x = x0;
  for (; x + n <= x1; x += n) {
    const auto h = hn::LoadU(df, row + x);
    const auto gx = AxisDiff(df, hn::LoadU(df, row + x - k), h, hn::LoadU(df, row + x + k), t);
    const auto gy = AxisDiff(df, hn::LoadU(df, up_k + x), h, hn::LoadU(df, down_k + x), t);
    const auto q = hn::MulAdd(hn::Set(df, t.qa), hn::Mul(gx, gx),
                              hn::MulAdd(hn::Set(df, 2.0f * t.qb), hn::Mul(gx, gy), hn::Mul(hn::Set(df, t.qc), hn::Mul(gy, gy))));
    const auto slope = hn::Sqrt(hn::Max(q, hn::Zero(df)));
    const auto e = hn::Min(hn::Set(df, 100.0f),
                           hn::Max(hn::Zero(df), hn::Mul(hn::Sub(slope, hn::Set(df, t.free_slope)), hn::Set(df, t.gain))));
    const auto l = hn::LoadU(df, row + x - 1), r = hn::LoadU(df, row + x + 1), a = hn::LoadU(df, up + x),
               b = hn::LoadU(df, down + x);
    const auto known_around = hn::And(hn::And(hn::Eq(l, l), hn::Eq(r, r)), hn::And(hn::Eq(a, a), hn::Eq(b, b)));
    const auto with_frontier = hn::IfThenElse(known_around, e, hn::Max(e, hn::Set(df, t.frontier_cost)));
    hn::StoreU(hn::IfThenElseZero(hn::Eq(h, h), with_frontier), df, out + x);
  }
  return x;
}

template <class DF, class V>
HWY_INLINE V Cost(DF df, V h, V edge, const CostTerms& t) {
  const auto c = hn::MulAdd(hn::Set(df, t.edge_weight), edge,
                            hn::Mul(hn::Set(df, t.height_weight), hn::Abs(hn::Sub(h, hn::Set(df, t.ground)))));
  return hn::IfThenElse(hn::Eq(h, h), hn::Min(hn::Set(df, 100.0f), c), hn::Set(df, t.unknown));
}

int CostRow(const float* h, const float* edge, const float* spread, int cols, const CostTerms& t, float* out) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df));
  int x = 0;
  if (!spread || HWY_TARGET == HWY_SCALAR) {  // one lane: no half vector to double
    if (spread) return 0;
    for (; x + n <= cols; x += n)
      hn::StoreU(Cost(df, hn::LoadU(df, h + x), hn::LoadU(df, edge + x), t), df, out + x);
    return x;
  }
  // spread[x / 2] for a vector of fine cells: half a vector of coarse ones, each widened to 64 bits and
  // doubled (v | v << 32), read back as floats: v0 v0 v1 v1 ...
#if HWY_TARGET != HWY_SCALAR
  const hn::Repartition<uint64_t, decltype(df)> d64;
  const hn::Rebind<uint32_t, decltype(d64)> d32_half;
  for (; x + n <= cols; x += n) {
    const auto wide = hn::PromoteTo(d64, hn::LoadU(d32_half, reinterpret_cast<const uint32_t*>(spread + x / 2)));
    const auto doubled = hn::BitCast(df, hn::Or(wide, hn::ShiftLeft<32>(wide)));
    const auto e = hn::Max(doubled, hn::LoadU(df, edge + x));
    hn::StoreU(Cost(df, hn::LoadU(df, h + x), e, t), df, out + x);
  }
#endif
  return x;
}

}  // namespace HWY_NAMESPACE
}  // namespace cost_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace cost_kernels {

HWY_EXPORT(EdgeCostInterior);
HWY_EXPORT(CostRow);

int edgeCostInterior(const float* row, const float* up, const float* down, const float* up_k, const float* down_k,
                     int k, int x0, int x1, const EdgeTerms& t, float* out) {
  return HWY_DYNAMIC_DISPATCH(EdgeCostInterior)(row, up, down, up_k, down_k, k, x0, x1, t, out);
}

int costRow(const float* h, const float* edge, const float* spread, int cols, const CostTerms& t, float* out) {
  return HWY_DYNAMIC_DISPATCH(CostRow)(h, edge, spread, cols, t, out);
}

}  // namespace cost_kernels
}  // namespace stm
#endif
