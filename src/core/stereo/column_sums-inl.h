// The window column sums of the edge SAD, |left - right| summed down the window's rows for every
// candidate, as both matchers keep them (sad_kernels.cpp; sgm_kernels.cpp's edge SAD cost): each row
// step adds the row entering the window and subtracts the one leaving it. A Highway per-target header (see
// winner_search-inl.h).
#if defined(STM_STEREO_COLUMN_SUMS_INL_H_) == defined(HWY_TARGET_TOGGLE)
#ifdef STM_STEREO_COLUMN_SUMS_INL_H_
#undef STM_STEREO_COLUMN_SUMS_INL_H_
#else
#define STM_STEREO_COLUMN_SUMS_INL_H_
#endif

#include <hwy/highway.h>

#include <cstdint>

#include "src/core/stereo/sad_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace sad {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

#if HWY_TARGET != HWY_SCALAR  // one lane: no halves
// The change of two vectors' column sums when a row enters and one leaves, |la - ra| - |ls - rs| (va, vs:
// la and ls broadcast; ra, rs: the candidates' right pixels), widened into lo and hi. The change is within
// +-126 (the edge images are 0..2 cap), so it is taken in 8-bit lanes, two vectors at once, and widened
// once: 6 fewer operations per pair than widening each absolute difference first.
template <class D, class V8>
HWY_INLINE void ColumnChangePair(D d, V8 va, V8 vs, const uint8_t* ra, const uint8_t* rs, hn::Vec<D>* lo,
                                 hn::Vec<D>* hi) {
  const hn::Repartition<uint8_t, D> d8x2;
  const hn::Repartition<int8_t, D> di8x2;
  const hn::Rebind<int8_t, D> di8;
  const hn::RebindToSigned<D> di16;
  const auto a = hn::LoadU(d8x2, ra), s = hn::LoadU(d8x2, rs);
  const auto change = hn::BitCast(di8x2, hn::Sub(hn::Sub(hn::Max(va, a), hn::Min(va, a)),
                                                 hn::Sub(hn::Max(vs, s), hn::Min(vs, s))));
  *lo = hn::BitCast(d, hn::PromoteTo(di16, hn::LowerHalf(di8, change)));
  *hi = hn::BitCast(d, hn::PromoteTo(di16, hn::UpperHalf(di8, change)));
}
#endif

// One vector of column c's sums (cs) updated by the rows entering (la, ra) and leaving (ls, rs); either
// pair may be null.
template <class D>
HWY_INLINE hn::Vec<D> UpdateColumnVector(D d, const uint8_t* la, const uint8_t* ra, const uint8_t* ls,
                                         const uint8_t* rs, int c, int j, uint16_t* cs) {
  const hn::Rebind<uint8_t, D> d8;
  auto v = hn::LoadU(d, cs + j);
  if (la) {
    const auto lv = hn::Set(d, static_cast<uint16_t>(la[c]));
    const auto r = hn::PromoteTo(d, hn::LoadU(d8, ra + c + j));
    v = hn::Add(v, hn::Sub(hn::Max(lv, r), hn::Min(lv, r)));
  }
  if (ls) {
    const auto lv = hn::Set(d, static_cast<uint16_t>(ls[c]));
    const auto r = hn::PromoteTo(d, hn::LoadU(d8, rs + c + j));
    v = hn::Sub(v, hn::Sub(hn::Max(lv, r), hn::Min(lv, r)));
  }
  hn::StoreU(v, d, cs + j);
  return v;
}

// colsum[c][d'] += |la[c] - ra[c + d']| - |ls[c] - rs[c + d']| for one column c (la/ra or ls/rs may be
// null).
template <class D>
HWY_INLINE void UpdateColumn(D d, const uint8_t* la, const uint8_t* ra, const uint8_t* ls, const uint8_t* rs, int c,
                             int nd, uint16_t* cs) {
  const int n = static_cast<int>(hn::Lanes(d));
  int j = 0;
#if HWY_TARGET != HWY_SCALAR
  if (la && ls) {
    const hn::Repartition<uint8_t, D> d8x2;
    const auto va = hn::Set(d8x2, la[c]), vs = hn::Set(d8x2, ls[c]);
    for (; j + 2 * n <= nd; j += 2 * n) {
      hn::Vec<D> lo, hi;
      ColumnChangePair(d, va, vs, ra + c + j, rs + c + j, &lo, &hi);
      hn::StoreU(hn::Add(hn::LoadU(d, cs + j), lo), d, cs + j);
      hn::StoreU(hn::Add(hn::LoadU(d, cs + j + n), hi), d, cs + j + n);
    }
  }
#endif
  for (; j < nd; j += n) UpdateColumnVector(d, la, ra, ls, rs, c, j, cs);
}

#if !HWY_HAVE_SCALABLE && HWY_TARGET != HWY_SCALAR
// UpdateColumn's work on a column of K vectors (col: column c's sums), with the new sums also returned in
// `sums`, for the caller's window to add without reloading what it just stored.
template <int K, class D>
HWY_INLINE void UpdateColumnRegisters(D d, const RowUpdate& u, int c, uint16_t* col, hn::Vec<D>* sums) {
  constexpr int n = static_cast<int>(hn::MaxLanes(D()));
  const hn::Repartition<uint8_t, D> d8x2;
  int k = 0;
  if (u.add_left && u.sub_left) {
    const auto va = hn::Set(d8x2, u.add_left[c]), vs = hn::Set(d8x2, u.sub_left[c]);
    for (; k + 1 < K; k += 2) {
      ColumnChangePair(d, va, vs, u.add_right + c + k * n, u.sub_right + c + k * n, &sums[k], &sums[k + 1]);
      sums[k] = hn::Add(hn::LoadU(d, col + k * n), sums[k]);
      sums[k + 1] = hn::Add(hn::LoadU(d, col + (k + 1) * n), sums[k + 1]);
      hn::StoreU(sums[k], d, col + k * n);
      hn::StoreU(sums[k + 1], d, col + (k + 1) * n);
    }
  }
  for (; k < K; ++k) sums[k] = UpdateColumnVector(d, u.add_left, u.add_right, u.sub_left, u.sub_right, c, k * n, col);
}
#endif

}  // namespace HWY_NAMESPACE
}  // namespace sad
}  // namespace stm
HWY_AFTER_NAMESPACE();

#endif  // STM_STEREO_COLUMN_SUMS_INL_H_
