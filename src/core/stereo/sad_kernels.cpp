// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/stereo/sad_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/core/stereo/sad_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace sad {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

using D16 = hn::CappedTag<uint16_t, 16>;

void UpdateColumnSums(const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                      int nd, uint16_t* colsum) {
  const D16 d16;
  const hn::Rebind<uint8_t, D16> d8;
  const int n = static_cast<int>(hn::Lanes(d16));
  for (int x = 0; x < width; ++x) {
    uint16_t* cs = colsum + static_cast<size_t>(x) * nd;
    const auto lva = hn::Set(d16, static_cast<uint16_t>(la ? la[x] : 0));
    const auto lvs = hn::Set(d16, static_cast<uint16_t>(ls ? ls[x] : 0));
    for (int j = 0; j < nd; j += n) {
      auto c = hn::LoadU(d16, cs + j);
      if (la) {
        const auto r = hn::PromoteTo(d16, hn::LoadU(d8, ra + x + j));
        c = hn::Add(c, hn::Sub(hn::Max(lva, r), hn::Min(lva, r)));
      }
      if (ls) {
        const auto r = hn::PromoteTo(d16, hn::LoadU(d8, rs + x + j));
        c = hn::Sub(c, hn::Sub(hn::Max(lvs, r), hn::Min(lvs, r)));
      }
      hn::StoreU(c, d16, cs + j);
    }
  }
}

inline float SubpixelOffset(int cm, int c0, int cp, bool parabola) {
  if (parabola) {
    const int denom = cm - 2 * c0 + cp;
    return denom > 0 ? 0.5f * static_cast<float>(cm - cp) / static_cast<float>(denom) : 0.0f;
  }
  // Equiangular (symmetric V) fit: SAD grows about linearly away from the true minimum, so a V fits it
  // better than a parabola and shows less pull towards integer disparities.
  const int rise = std::max(cm, cp) - c0;
  return rise > 0 ? 0.5f * static_cast<float>(cm - cp) / static_cast<float>(rise) : 0.0f;
}

void MatchRow(const uint16_t* cs, const RowParams& p, uint16_t* buf, int* best_index, float* out,
              uint16_t* right_cost, uint16_t* right_index) {
  const D16 d16;
  const int n = static_cast<int>(hn::Lanes(d16));
  const int w = p.width, nd = p.num_disp, r = p.radius, base = p.base;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  constexpr uint16_t kInvalid = 0xFFFF;
  // Window sums at x = 0 with replicated borders.
  std::fill(buf, buf + nd, 0);
  for (int k = -r; k <= r; ++k) {
    const uint16_t* col = cs + static_cast<size_t>(std::clamp(k, 0, w - 1)) * nd;
    for (int j = 0; j < nd; j += n) hn::StoreU(hn::Add(hn::LoadU(d16, buf + j), hn::LoadU(d16, col + j)), d16, buf + j);
  }
  const auto invalid = hn::Set(d16, kInvalid);
  for (int x = 0; x < w; ++x) {
    // Slide one column and take the minimum in the same pass.
    auto vmin = invalid;
    if (x > 0) {
      const uint16_t* add = cs + static_cast<size_t>(std::min(x + r, w - 1)) * nd;
      const uint16_t* sub = cs + static_cast<size_t>(std::max(x - r - 1, 0)) * nd;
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
    const uint16_t best_cost = hn::GetLane(hn::MinOfLanes(d16, vmin));
    const auto vbest = hn::Set(d16, best_cost);
    int best = -1;
    for (int j = (first_valid / n) * n; j < nd && best < 0; j += n) {
      const intptr_t i = hn::FindFirstTrue(d16, hn::Eq(costs(j), vbest));
      if (i >= 0) best = j + static_cast<int>(i);
    }
    // A minimum on the edge of the search range (or of the valid candidates) is out of range: no
    // disparity rather than a clipped one.
    bool ok = best > first_valid && best < nd - 1;
    if (ok && p.uniqueness_ratio > 0) {
      uint16_t second = kInvalid;
      for (int j = first_valid; j < nd; ++j)
        if ((j < best - 1 || j > best + 1) && buf[j] < second) second = buf[j];
      ok = static_cast<int>(second) * 100 > static_cast<int>(best_cost) * (100 + p.uniqueness_ratio);
    }
    if (ok) {
      out[x] = static_cast<float>(base - best) - SubpixelOffset(buf[best - 1], best_cost, buf[best + 1], p.parabola);
      best_index[x] = best;
    } else {
      out[x] = nan;
      best_index[x] = -1;
    }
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

}  // namespace HWY_NAMESPACE
}  // namespace sad
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace sad {

HWY_EXPORT(UpdateColumnSums);
HWY_EXPORT(MatchRow);

void updateColumnSums(const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int width,
                      int num_disp, uint16_t* colsum) {
  HWY_DYNAMIC_DISPATCH(UpdateColumnSums)(la, ra, ls, rs, width, num_disp, colsum);
}

void matchRow(const uint16_t* colsum, const RowParams& p, uint16_t* buf, int* best_index, float* out,
              uint16_t* right_cost, uint16_t* right_index) {
  HWY_DYNAMIC_DISPATCH(MatchRow)(colsum, p, buf, best_index, out, right_cost, right_index);
}

}  // namespace sad
}  // namespace stm
#endif
