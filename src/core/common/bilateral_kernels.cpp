// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/common/bilateral_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>

#include "src/core/common/bilateral_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace bilateral_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int FilterRow(const Window& w, int xa, int xb, float* out) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df));
  const int r = w.radius, side = 2 * r + 1;
  const auto one = hn::Set(df, 1.0f), zero = hn::Zero(df), inv_c2 = hn::Set(df, w.inv_c2);
  auto filter = [&](int x) {
    const auto c = hn::LoadU(df, w.centre + x);
    auto sum = zero, weight = zero;
    for (int dy = -r; dy <= r; ++dy) {
      const float* row = w.centre + dy * w.stride + x;
      const float* ws = w.space_weights + (dy + r) * side + r;
      for (int dx = -r; dx <= r; ++dx) {
        const auto nb = hn::LoadU(df, row + dx);
        const auto d = hn::Sub(nb, c);
        const auto t = hn::Max(zero, hn::NegMulAdd(hn::Mul(d, d), inv_c2, one));  // 1 - d^2 / c^2
        const auto wt = hn::Mul(hn::Set(df, ws[dx]), hn::Mul(t, t));
        sum = hn::MulAdd(wt, nb, sum);
        weight = hn::Add(weight, wt);
      }
    }
    // The centre tap gives every pixel with a value a weight of at least 1.
    const auto filtered = hn::Div(sum, weight);
    hn::StoreU(hn::IfThenElse(hn::Eq(c, hn::Set(df, w.far)), hn::Set(df, w.missing), filtered), df, out + x);
  };
  int x = xa;
  for (; x + n <= xb; x += n) filter(x);
  // The rest as one more vector ending at xb, over pixels already done (the same values again) or left of
  // xa (sentinels, so `missing`, which the caller has written there): a height map's rows are short spans,
  // and their scalar tails were half the smoothing's time.
  if (x < xb && xb >= n) {
    filter(xb - n);
    x = xb;
  }
  return x;
}

}  // namespace HWY_NAMESPACE
}  // namespace bilateral_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace bilateral_kernels {

HWY_EXPORT(FilterRow);

int filterRow(const Window& w, int xa, int xb, float* out) { return HWY_DYNAMIC_DISPATCH(FilterRow)(w, xa, xb, out); }

float filterPixel(const Window& w, int x) {
  const float c = w.centre[x];
  if (c == w.far) return w.missing;
  const int r = w.radius, side = 2 * r + 1;
  float sum = 0.0f, weight = 0.0f;
  for (int dy = -r; dy <= r; ++dy) {
    const float* row = w.centre + dy * w.stride + x;
    for (int dx = -r; dx <= r; ++dx) {
      const float d = row[dx] - c;
      const float t = std::max(0.0f, 1.0f - d * d * w.inv_c2);
      const float wt = w.space_weights[(dy + r) * side + dx + r] * (t * t);
      sum += wt * row[dx];
      weight += wt;
    }
  }
  return sum / weight;
}

}  // namespace bilateral_kernels
}  // namespace stm
#endif
