// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/stereo/sad_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/stereo/sad_kernels.h"
#include "src/core/stereo/winner_search-inl.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace sad {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

// Two widths: 16 lanes of uint16 work for every multiple of 16 disparities; where the CPU has 512-bit
// vectors and the range is a multiple of 32 (64, 96, 128: the usual ones), 32 lanes halve the work.
using D16 = hn::CappedTag<uint16_t, 16>;
using D32 = hn::CappedTag<uint16_t, 32>;

// colsum[c][d'] += |la[c] - ra[c + d']| - |ls[c] - rs[c + d']| for one column c.
template <class D>
HWY_INLINE void UpdateColumn(D d, const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int c,
                             int nd, uint16_t* cs) {
  const hn::Rebind<uint8_t, D> d8;
  const int n = static_cast<int>(hn::Lanes(d));
  const auto lva = hn::Set(d, static_cast<uint16_t>(la ? la[c] : 0));
  const auto lvs = hn::Set(d, static_cast<uint16_t>(ls ? ls[c] : 0));
  for (int j = 0; j < nd; j += n) {
    auto v = hn::LoadU(d, cs + j);
    if (la) {
      const auto r = hn::PromoteTo(d, hn::LoadU(d8, ra + c + j));
      v = hn::Add(v, hn::Sub(hn::Max(lva, r), hn::Min(lva, r)));
    }
    if (ls) {
      const auto r = hn::PromoteTo(d, hn::LoadU(d8, rs + c + j));
      v = hn::Sub(v, hn::Sub(hn::Max(lvs, r), hn::Min(lvs, r)));
    }
    hn::StoreU(v, d, cs + j);
  }
}

void UpdateColumnSums(const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                      int nd, uint16_t* colsum) {
  for (int x = 0; x < width; ++x) UpdateColumn(D16(), la, ra, ls, rs, x, nd, colsum + static_cast<size_t>(x) * nd);
}

template <class D>
void MatchRowT(D d16, uint16_t* cs, const RowUpdate& u, const RowParams& p, uint16_t* buf, int32_t* best_index,
               const FitCosts& fit, uint16_t* right_cost, uint16_t* right_index) {
  const int n = static_cast<int>(hn::Lanes(d16));
  const int w = p.width, nd = p.num_disp, r = p.radius, base = p.base;
  constexpr uint16_t kInvalid = 0xFFFF;
  // The column sums move down one row as the window moves along it: column c is updated just before the
  // window first reads it, so each row's sums stream through the cache once (not once to update and
  // again to match), and the column that leaves the window, 2r + 1 steps later, is still in L1.
  const bool update = u.add_left || u.sub_left;
  auto column = [&](int c) { return cs + static_cast<size_t>(c) * nd; };
  if (update)
    for (int c = 0; c <= std::min(r, w - 1); ++c)
      UpdateColumn(d16, u.add_left, u.add_right, u.sub_left, u.sub_right, c, nd, column(c));
  // Window sums at x = 0 with replicated borders.
  std::fill(buf, buf + nd, 0);
  for (int k = -r; k <= r; ++k) {
    const uint16_t* col = column(std::clamp(k, 0, w - 1));
    for (int j = 0; j < nd; j += n) hn::StoreU(hn::Add(hn::LoadU(d16, buf + j), hn::LoadU(d16, col + j)), d16, buf + j);
  }
  const auto invalid = hn::Set(d16, kInvalid);
  for (int x = 0; x < w; ++x) {
    // Slide one column and take the minimum in the same pass.
    auto vmin = invalid;
    if (x > 0) {
      if (update && x + r <= w - 1)
        UpdateColumn(d16, u.add_left, u.add_right, u.sub_left, u.sub_right, x + r, nd, column(x + r));
      const uint16_t* add = column(std::min(x + r, w - 1));
      const uint16_t* sub = column(std::max(x - r - 1, 0));
      for (int j = 0; j < nd; j += n) {
        const auto v = hn::Sub(hn::Add(hn::LoadU(d16, buf + j), hn::LoadU(d16, add + j)), hn::LoadU(d16, sub + j));
        hn::StoreU(v, d16, buf + j);
        vmin = hn::Min(vmin, v);
      }
    } else {
      for (int j = 0; j < nd; j += n) vmin = hn::Min(vmin, hn::LoadU(d16, buf + j));
    }
    // Candidates whose right pixel would fall left of the image (d > x, that is d' < first_valid) are not
    // valid: near the left edge they read as the invalid cost, so one vector search serves every column.
    const int first_valid = std::max(0, base - x);
    const auto last_invalid = hn::Set(d16, static_cast<uint16_t>(std::max(first_valid - 1, 0)));
    auto costs = [&](int j) {
      const auto v = hn::LoadU(d16, buf + j);
      if (first_valid == 0 || j >= first_valid) return v;
      return hn::IfThenElse(hn::Gt(hn::Iota(d16, static_cast<uint16_t>(j)), last_invalid), v, invalid);
    };
    if (first_valid > 0) {  // the left-edge columns: the minimum over valid candidates only
      vmin = invalid;
      for (int j = 0; j < nd; j += n) vmin = hn::Min(vmin, costs(j));
    }
    // Window sums never reach 0xFFFF (at most 21 * 21 * 126), so the minimum is a valid candidate's.
    uint16_t best_cost = 0;
    const int best = stereo::HWY_NAMESPACE::FindWinner(d16, vmin, costs, buf, nd, first_valid, p.uniqueness_ratio,
                                                       &best_cost);
    const bool ok = best >= 0;
    // The sub-pixel fit is left to a vector pass over the row (FitRow): done here it was a scalar
    // division on every pixel's critical path, about a third of the row's time.
    best_index[x] = ok ? best : -1;
    fit.minus[x] = ok ? buf[best - 1] : 0;
    fit.centre[x] = best_cost;
    fit.plus[x] = ok ? buf[best + 1] : 0;
    if (right_cost) {
      // Right-reference winner for every right pixel x + d' - base this left pixel can match.
      uint16_t* rc = right_cost + x;
      uint16_t* ri = right_index + x;
      for (int j = first_valid; j < nd; ++j)
        if (buf[j] < rc[j]) {
          rc[j] = buf[j];
          ri[j] = static_cast<uint16_t>(j);
        }
    }
  }
}

void MatchRow(uint16_t* cs, const RowUpdate& u, const RowParams& p, uint16_t* buf, int32_t* best_index,
              const FitCosts& fit, uint16_t* right_cost, uint16_t* right_index) {
  if (p.num_disp % static_cast<int>(hn::Lanes(D32())) == 0)
    MatchRowT(D32(), cs, u, p, buf, best_index, fit, right_cost, right_index);
  else
    MatchRowT(D16(), cs, u, p, buf, best_index, fit, right_cost, right_index);
}

void FitRow(const int32_t* best_index, const FitCosts& fit, int width, int base, bool parabola, float* out) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto half = hn::Set(df, 0.5f), zero = hn::Zero(df), two = hn::Set(df, 2.0f);
  const auto vbase = hn::Set(di, base), none = hn::Set(di, -1);
  const auto nan = hn::Set(df, std::numeric_limits<float>::quiet_NaN());
  HWY_ALIGN float tail[hn::MaxLanes(df)];
  for (int x = 0; x < width; x += n) {  // the buffers have room for a whole last vector
    const auto best = hn::LoadU(di, best_index + x);
    const auto cm = hn::ConvertTo(df, hn::LoadU(di, fit.minus + x));
    const auto c0 = hn::ConvertTo(df, hn::LoadU(di, fit.centre + x));
    const auto cp = hn::ConvertTo(df, hn::LoadU(di, fit.plus + x));
    // Parabola: vertex of the parabola through the three costs. Equiangular (symmetric V, the default):
    // SAD grows about linearly away from the true minimum, so a V fits it better than a parabola and
    // shows less pull towards integer disparities.
    const auto rise = parabola ? hn::Add(hn::Sub(cm, hn::Mul(two, c0)), cp) : hn::Sub(hn::Max(cm, cp), c0);
    const auto positive = hn::Gt(rise, zero);
    const auto offset = hn::IfThenElseZero(positive, hn::Div(hn::Mul(half, hn::Sub(cm, cp)),
                                                             hn::IfThenElse(positive, rise, hn::Set(df, 1.0f))));
    const auto d = hn::Sub(hn::ConvertTo(df, hn::Sub(vbase, best)), offset);
    const auto valid = hn::RebindMask(df, hn::Gt(best, none));
    const auto v = hn::IfThenElse(valid, d, nan);
    if (x + n <= width) hn::StoreU(v, df, out + x);
    else {  // the output row has no room past its end
      hn::Store(v, df, tail);
      std::copy(tail, tail + (width - x), out + x);
    }
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace sad
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace sad {

HWY_EXPORT(UpdateColumnSums);
HWY_EXPORT(MatchRow);
HWY_EXPORT(FitRow);

void updateColumnSums(const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                      int num_disp, uint16_t* colsum) {
  HWY_DYNAMIC_DISPATCH(UpdateColumnSums)(la, ra, ls, rs, width, num_disp, colsum);
}

void matchRow(uint16_t* colsum, const RowUpdate& update, const RowParams& p, uint16_t* buf, int32_t* best_index,
              const FitCosts& fit, uint16_t* right_cost, uint16_t* right_index) {
  HWY_DYNAMIC_DISPATCH(MatchRow)(colsum, update, p, buf, best_index, fit, right_cost, right_index);
}

void fitRow(const int32_t* best_index, const FitCosts& fit, int width, int base, bool parabola, float* out) {
  HWY_DYNAMIC_DISPATCH(FitRow)(best_index, fit, width, base, parabola, out);
}

}  // namespace sad
}  // namespace stm
#endif
