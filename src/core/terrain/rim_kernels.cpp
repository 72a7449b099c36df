// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/terrain/rim_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <cmath>

#include "src/core/common/compress-inl.h"
#include "src/core/terrain/rim_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace rim_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using simd::HWY_NAMESPACE::CompressLanes;

// The cells k steps along each lane's ray, and whether they are on the grid. Written as isRim's
// arithmetic: (centre) + (k * direction), floored, and tested in floats as there: NaN (an infinite
// sensor's direction) fails every compare, whereas its conversion to an integer is the target's own
// (INT_MIN on x86, which the grid test rejected, but 0 on Arm, a cell of the grid: NEON found rims for a
// sensor at infinity).
template <class DF, class VF = hn::Vec<DF>>
HWY_INLINE hn::Vec<hn::RebindToSigned<DF>> StepCell(DF df, const RimGrid& g, VF cx, VF cy, VF ax, VF ay, VF k,
                                                    hn::Mask<hn::RebindToSigned<DF>>* on_grid) {
  const hn::RebindToSigned<DF> di;
  const auto fx = hn::Floor(hn::Add(cx, hn::Mul(k, ax)));
  const auto fy = hn::Floor(hn::Add(cy, hn::Mul(k, ay)));
  const auto zero = hn::Zero(df);
  *on_grid = hn::RebindMask(di, hn::And(hn::And(hn::Ge(fx, zero), hn::Ge(fy, zero)),
                                        hn::And(hn::Lt(fx, hn::Set(df, static_cast<float>(g.cols))),
                                                hn::Lt(fy, hn::Set(df, static_cast<float>(g.rows))))));
  const auto px = hn::ConvertTo(di, fx), py = hn::ConvertTo(di, fy);
  return hn::Add(hn::Mul(py, hn::Set(di, static_cast<int32_t>(g.stride))), px);
}

size_t FindRims(const RimGrid& g, int y, const uint8_t* inside, int32_t* out) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const hn::Rebind<uint8_t, decltype(di)> d8;
  const int n = static_cast<int>(hn::Lanes(df));
  const float* row = g.heights + static_cast<size_t>(y) * g.stride;
  const auto cy = hn::Set(df, y + 0.5f);
  const auto dy = hn::Sub(cy, hn::Set(df, g.sensor_y));
  size_t count = 0;
  int x = 0;
  for (; x + n <= g.cols; x += n) {
    const auto z = hn::LoadU(df, row + x);
    const auto outer = hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, inside + x)), hn::Zero(di));
    auto candidate = hn::And(hn::RebindMask(df, outer), hn::Not(hn::IsNaN(z)));
    if (hn::AllFalse(df, candidate)) continue;
    const auto cx = hn::Add(hn::ConvertTo(df, hn::Iota(di, x)), hn::Set(df, 0.5f));
    const auto dx = hn::Sub(cx, hn::Set(df, g.sensor_x));
    const auto norm = hn::Sqrt(hn::Add(hn::Mul(dx, dx), hn::Mul(dy, dy)));
    candidate = hn::And(candidate, hn::Ge(norm, hn::Set(df, 1.0f)));
    const auto ax = hn::Div(dx, norm), ay = hn::Div(dy, norm);
    // The first unknown cell along each ray, while it is on the grid.
    auto searching = hn::RebindMask(di, candidate);
    auto gap = hn::Zero(di);
    for (int k = 1; k <= g.cells && !hn::AllFalse(di, searching); ++k) {
      hn::Mask<decltype(di)> on_grid;
      const auto at = StepCell(df, g, cx, cy, ax, ay, hn::Set(df, static_cast<float>(k)), &on_grid);
      searching = hn::And(searching, on_grid);
      const auto q = hn::GatherIndex(df, g.heights, hn::IfThenElseZero(searching, at));
      const auto unknown = hn::And(searching, hn::RebindMask(di, hn::IsNaN(q)));
      gap = hn::IfThenElse(unknown, hn::Set(di, k), gap);
      searching = hn::AndNot(unknown, searching);
    }
    const auto has_gap = hn::Gt(gap, hn::Zero(di));
    if (hn::AllFalse(di, has_gap)) continue;
    // Beyond the gap, the first known cell: a step up when it is higher than the cell by step_up_m.
    const auto gap_f = hn::ConvertTo(df, gap);
    const auto top = hn::Add(z, hn::Set(df, g.step_up_m));
    searching = has_gap;
    auto step_up = hn::Eq(gap, hn::Set(di, -1));  // all false
    for (int j = 1; j <= g.lookahead && !hn::AllFalse(di, searching); ++j) {
      hn::Mask<decltype(di)> on_grid;
      const auto at = StepCell(df, g, cx, cy, ax, ay, hn::Add(gap_f, hn::Set(df, static_cast<float>(j))), &on_grid);
      searching = hn::And(searching, on_grid);
      const auto q = hn::GatherIndex(df, g.heights, hn::IfThenElseZero(searching, at));
      const auto known = hn::AndNot(hn::RebindMask(di, hn::IsNaN(q)), searching);
      step_up = hn::Or(step_up, hn::And(known, hn::RebindMask(di, hn::Gt(q, top))));
      searching = hn::AndNot(known, searching);
    }
    const auto rim = hn::AndNot(step_up, has_gap);
    hn::StoreU(CompressLanes(di, hn::Iota(di, y * g.cols + x), rim), di, out + count);
    count += hn::CountTrue(di, rim);
  }
  for (; x < g.cols; ++x)
    if (!inside[x] && isRim(g, x, y)) out[count++] = y * g.cols + x;
  return count;
}

}  // namespace HWY_NAMESPACE
}  // namespace rim_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace rim_kernels {

HWY_EXPORT(FindRims);

size_t findRims(const RimGrid& g, int y, const uint8_t* inside, int32_t* out) {
  return HWY_DYNAMIC_DISPATCH(FindRims)(g, y, inside, out);
}

bool isRim(const RimGrid& g, int x, int y) {
  const float z = g.heights[static_cast<size_t>(y) * g.stride + x];
  if (std::isnan(z)) return false;
  const float cx = x + 0.5f, cy = y + 0.5f;
  const float dx = cx - g.sensor_x, dy = cy - g.sensor_y;
  const float norm = std::sqrt(dx * dx + dy * dy);
  if (!(norm >= 1.0f)) return false;  // also a sensor that is not finite, as the vector test
  const float ax = dx / norm, ay = dy / norm;
  // The cell `s` steps along the ray, or false off the grid.
  auto cell = [&](int s, float* h) {
    const float fx = std::floor(cx + static_cast<float>(s) * ax), fy = std::floor(cy + static_cast<float>(s) * ay);
    // Written so that NaN (an infinite sensor's direction) is off the grid too.
    if (!(fx >= 0.0f && fy >= 0.0f && fx < static_cast<float>(g.cols) && fy < static_cast<float>(g.rows))) return false;
    *h = g.heights[static_cast<size_t>(fy) * g.stride + static_cast<size_t>(fx)];
    return true;
  };
  int gap = 0;
  float h = 0.0f;
  for (int k = 1; k <= g.cells && cell(k, &h); ++k)
    if (std::isnan(h)) {
      gap = k;
      break;
    }
  if (!gap) return false;
  for (int j = gap + 1; j <= gap + g.lookahead && cell(j, &h); ++j)
    if (!std::isnan(h)) return !(h > z + g.step_up_m);
  return true;
}

}  // namespace rim_kernels
}  // namespace stm
#endif
