// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/stereo/sad_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/stereo/column_sums-inl.h"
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

template <class D>
void UpdateColumnSumsT(D d, const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                       int nd, uint16_t* colsum) {
  for (int x = 0; x < width; ++x) UpdateColumn(d, la, ra, ls, rs, x, nd, colsum + static_cast<size_t>(x) * nd);
}

// The whole row's columns (the semi-global mode's edge SAD, once a row): 32 lanes where the CPU has them
// and the range is a multiple of 32, as the matcher's rows.
void UpdateColumnSums(const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                      int nd, uint16_t* colsum) {
  if (nd % static_cast<int>(hn::Lanes(D32())) == 0) UpdateColumnSumsT(D32(), la, ra, ls, rs, width, nd, colsum);
  else UpdateColumnSumsT(D16(), la, ra, ls, rs, width, nd, colsum);
}

// One pixel's winner into the row's outputs, from its window sums buf.
HWY_INLINE void EmitWinner(int x, int best, uint16_t best_cost, const uint16_t* buf, int nd, int first_valid,
                           const FitCosts& fit, int32_t* best_index, uint16_t* right_cost, uint16_t* right_index) {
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

#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
// MatchRowT's loop from column x0 on, for ranges of K vectors, where every candidate has a right pixel
// (x0 >= base): the window sums stay in K registers, and the column that enters the window comes from the
// registers it was just updated in. The general loop keeps the sums in buf and reloads them at every
// pixel, a store-to-load round trip on the chain from one pixel to the next. (buf is still written: the
// sub-pixel fit and the optional checks read it.)
template <int K, class D>
void MatchRowRegisters(D d16, uint16_t* cs, const RowUpdate& u, const RowParams& p, uint16_t* buf, int x0,
                       int32_t* best_index, const FitCosts& fit, uint16_t* right_cost, uint16_t* right_index) {
  constexpr int n = static_cast<int>(hn::MaxLanes(D()));
  const int w = p.width, nd = K * n, r = p.radius;
  auto column = [&](int c) { return cs + static_cast<size_t>(c) * nd; };
  hn::Vec<D> win[K], add[K];
  for (int k = 0; k < K; ++k) win[k] = hn::LoadU(d16, buf + k * n);
  for (int x = x0; x < w; ++x) {
    const int c = x + r;
    if (c <= w - 1) {
      UpdateColumnRegisters<K>(d16, u, c, column(c), add);
    } else {  // replicated right border: the last column again
      for (int k = 0; k < K; ++k) add[k] = hn::LoadU(d16, column(w - 1) + k * n);
    }
    const uint16_t* sub = column(std::max(x - r - 1, 0));
    auto vmin = hn::Set(d16, 0xFFFF);
    for (int k = 0; k < K; ++k) {
      win[k] = hn::Sub(hn::Add(win[k], add[k]), hn::LoadU(d16, sub + k * n));
      hn::StoreU(win[k], d16, buf + k * n);
      vmin = hn::Min(vmin, win[k]);
    }
    uint16_t best_cost = 0;
    int best = stereo::HWY_NAMESPACE::LowestAtMinimum<K>(d16, win, vmin, &best_cost);
    best = stereo::HWY_NAMESPACE::AcceptWinnerInRegisters<K>(d16, win, best, best_cost, nd, 0, p.uniqueness_ratio);
    EmitWinner(x, best, best_cost, buf, nd, 0, fit, best_index, right_cost, right_index);
  }
}

// MatchRowRegisters for a run-time count of vectors, 1 to 8.
template <class D>
void MatchRowRegisters(D d16, int vectors, uint16_t* cs, const RowUpdate& u, const RowParams& p, uint16_t* buf,
                       int x0, int32_t* best_index, const FitCosts& fit, uint16_t* right_cost,
                       uint16_t* right_index) {
  switch (vectors) {
#define STM_SAD_REGISTERS(K) \
  case K:                    \
    return MatchRowRegisters<K>(d16, cs, u, p, buf, x0, best_index, fit, right_cost, right_index);
    STM_SAD_REGISTERS(1)
    STM_SAD_REGISTERS(2)
    STM_SAD_REGISTERS(3)
    STM_SAD_REGISTERS(4)
    STM_SAD_REGISTERS(5)
    STM_SAD_REGISTERS(6)
    STM_SAD_REGISTERS(7)
    STM_SAD_REGISTERS(8)
#undef STM_SAD_REGISTERS
  }
}
#endif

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
  // The window at x = centre: the columns up to its right edge moved down, their sums (replicated
  // borders) in buf.
  auto start_window = [&](int centre) {
    if (update)
      for (int c = 0; c <= std::min(centre + r, w - 1); ++c)
        UpdateColumn(d16, u.add_left, u.add_right, u.sub_left, u.sub_right, c, nd, column(c));
    std::fill(buf, buf + nd, 0);
    for (int k = -r; k <= r; ++k) {
      const uint16_t* col = column(std::clamp(centre + k, 0, w - 1));
      for (int j = 0; j < nd; j += n)
        hn::StoreU(hn::Add(hn::LoadU(d16, buf + j), hn::LoadU(d16, col + j)), d16, buf + j);
    }
  };
  // From x = base on every candidate has a right pixel: ranges of up to 8 vectors go on in registers.
#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
  const int vectors = nd / n;
  const bool registers = vectors <= 8 && nd % n == 0 && base >= 1 && base < w;
  if (registers && !right_cost) {
    // Left of base no pixel gets a disparity (the matcher clears them: their true match may lie outside
    // the right image), and without the left-right check nothing else reads their winners: there only the
    // column sums move down, and the window starts at x = base - 1. (11 % of a 640x480 frame's pixels.)
    start_window(base - 1);
    std::fill(best_index, best_index + base, -1);
    return MatchRowRegisters(d16, vectors, cs, u, p, buf, base, best_index, fit, right_cost, right_index);
  }
#endif
  start_window(0);
  const auto invalid = hn::Set(d16, kInvalid);
  int x_end = w;
#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
  if (registers) x_end = base;
#endif
  for (int x = 0; x < x_end; ++x) {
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
    const int best =
        stereo::HWY_NAMESPACE::FindWinner(d16, vmin, costs, nd, first_valid, p.uniqueness_ratio, &best_cost);
    EmitWinner(x, best, best_cost, buf, nd, first_valid, fit, best_index, right_cost, right_index);
  }
#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
  if (x_end < w) MatchRowRegisters(d16, vectors, cs, u, p, buf, x_end, best_index, fit, right_cost, right_index);
#endif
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
