// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/stereo/hole_fill_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/stereo/hole_fill_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace hole_fill {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// kMedian9Pairs on vectors of pixels.
template <class V>
HWY_INLINE V Median9(V* p) {
  for (const auto& pair : kMedian9Pairs) {
    const V lo = hn::Min(p[pair[0]], p[pair[1]]);
    p[pair[1]] = hn::Max(p[pair[0]], p[pair[1]]);
    p[pair[0]] = lo;
  }
  return p[4];
}

int FillRow(const Rows& r, int xa, int xb) {
  const hn::ScalableTag<float> df;
  using V = hn::Vec<decltype(df)>;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto inf = hn::Set(df, std::numeric_limits<float>::infinity());
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), five = hn::Set(df, 5.0f);
  const float* rows[3] = {r.above, r.row, r.below};
  int x = xa;
  for (; x + n <= xb; x += n) {
    const V c = hn::LoadU(df, r.row + x);
    const auto hole = hn::IsNaN(c);  // (Ne is an ordered compare: false for NaN)
    if (hn::AllFalse(df, hole)) continue;  // most vectors
    V fill = c;
    if (r.median) {
      // Invalid neighbours count as +inf; the median is taken where at least five of the nine are valid.
      V v[9];
      V valid = zero;
      for (int k = 0; k < 9; ++k) {
        const V s = hn::LoadU(df, rows[k / 3] + x + k % 3 - 1);
        v[k] = hn::IfThenElse(hn::Eq(s, s), s, inf);
        valid = hn::Add(valid, hn::IfThenElseZero(hn::Lt(v[k], inf), one));
      }
      const auto enough = hn::Ge(valid, five);
      // The band left of the search range is all holes with no valid neighbour: no median to take.
      if (!hn::AllFalse(df, enough)) fill = hn::IfThenElse(enough, Median9(v), c);
    }
    if (r.previous) {
      const V p = hn::LoadU(df, r.previous + x);
      fill = hn::IfThenElse(hn::Eq(p, p), p, fill);
    }
    hn::StoreU(hn::IfThenElse(hole, fill, c), df, r.out + x);
  }
  return x;
}

}  // namespace HWY_NAMESPACE
}  // namespace hole_fill
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace hole_fill {

HWY_EXPORT(FillRow);

int fillRow(const Rows& r, int xa, int xb) { return HWY_DYNAMIC_DISPATCH(FillRow)(r, xa, xb); }

void fillPixel(const Rows& r, int x) {
  if (!std::isnan(r.row[x])) return;
  if (r.previous && !std::isnan(r.previous[x])) {
    r.out[x] = r.previous[x];
    return;
  }
  if (!r.median) return;
  // Invalid neighbours and those outside the image count as +inf, as in the paper's pseudo-code: the
  // median is then finite only when at least five of the nine are valid.
  const float inf = std::numeric_limits<float>::infinity();
  const float* rows[3] = {r.above, r.row, r.below};
  float v[9];
  int valid = 0;
  for (int k = 0; k < 9; ++k) {
    const int xx = x + k % 3 - 1;
    const float value = (rows[k / 3] && xx >= 0 && xx < r.width) ? rows[k / 3][xx] : inf;
    v[k] = std::isnan(value) ? inf : value;
    valid += v[k] < inf;
  }
  if (valid < 5) return;
  for (const auto& pair : kMedian9Pairs) {
    const float lo = std::min(v[pair[0]], v[pair[1]]);
    v[pair[1]] = std::max(v[pair[0]], v[pair[1]]);
    v[pair[0]] = lo;
  }
  r.out[x] = v[4];
}

}  // namespace hole_fill
}  // namespace stm
#endif
