// ICP's Highway kernels (fusion_kernels.h): the point-to-plane sums against the packed model, the
// model's packing and the frame's (packSurface). Highway's dynamic dispatch: this file is compiled once
// per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/fusion/icp_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>

#include "src/core/common/compress-inl.h"
#include "src/core/common/masked_gather-inl.h"
#include "src/core/fusion/fusion_kernels.h"
#include "src/core/fusion/pixel_pairs-inl.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace fusion_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int AccumulateIcpBatch(const IcpBatch& r, float* sums, int* overlap) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  using V = hn::Vec<decltype(df)>;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const auto minus1 = hn::Set(di, -1);
  const auto mcols = hn::Set(di, r.model_cols), mrows = hn::Set(di, r.model_rows), mstep = hn::Set(di, r.model_step);
  const auto unit = hn::Set(df, r.model_unit), normal_unit = hn::Set(df, r.model_normal_unit);
  const auto mcx = hn::Set(df, r.model_centre[0]), mcy = hn::Set(df, r.model_centre[1]), mcz = hn::Set(df, r.model_centre[2]);
  // nx's packed "no surface" (ModelPyramid::kPackedNoSurface) in a word's high half.
  const int32_t no_surface = static_cast<int32_t>(0x80000000u);
  auto transform = [&](const float* R, const float* t, V x, V y, V z, V* ox, V* oy, V* oz) {
    *ox = hn::MulAdd(hn::Set(df, R[0]), x, hn::MulAdd(hn::Set(df, R[1]), y, hn::MulAdd(hn::Set(df, R[2]), z, hn::Set(df, t ? t[0] : 0.0f))));
    *oy = hn::MulAdd(hn::Set(df, R[3]), x, hn::MulAdd(hn::Set(df, R[4]), y, hn::MulAdd(hn::Set(df, R[5]), z, hn::Set(df, t ? t[1] : 0.0f))));
    *oz = hn::MulAdd(hn::Set(df, R[6]), x, hn::MulAdd(hn::Set(df, R[7]), y, hn::MulAdd(hn::Set(df, R[8]), z, hn::Set(df, t ? t[2] : 0.0f))));
  };
  V acc[28];
  for (V& a : acc) a = zero;
  int count = 0;
  for (int k0 = 0; k0 < r.count; k0 += n) {
    const V ncx = hn::LoadU(df, r.nx + k0);
    const auto lane = hn::Add(hn::Iota(di, 0), hn::Set(di, k0));
    auto m = hn::And(hn::RebindMask(df, hn::Lt(lane, hn::Set(di, r.count))), hn::Eq(ncx, ncx));  // not padding
    const V ncy = hn::LoadU(df, r.ny + k0), ncz = hn::LoadU(df, r.nz + k0);
    const V vx = hn::LoadU(df, r.x + k0), vy = hn::LoadU(df, r.y + k0), vz = hn::LoadU(df, r.z + k0);
    V px, py, pz, qx, qy, qz;
    transform(r.R_wc, r.t_wc, vx, vy, vz, &px, &py, &pz);
    transform(r.R_mw, r.t_mw, px, py, pz, &qx, &qy, &qz);
    m = hn::And(m, hn::Gt(qz, zero));
    const V iz = hn::Div(one, hn::IfThenElse(m, qz, one));
    // Truncation towards zero, as the scalar static_cast<int> the projection was written with.
    const auto u = hn::ConvertTo(di, hn::MulAdd(hn::Mul(hn::Set(df, r.fx), qx), iz, hn::Add(hn::Set(df, r.cx), half)));
    const auto v = hn::ConvertTo(di, hn::MulAdd(hn::Mul(hn::Set(df, r.fy), qy), iz, hn::Add(hn::Set(df, r.cy), half)));
    auto mi = hn::And(hn::RebindMask(di, m), hn::And(hn::And(hn::Gt(u, minus1), hn::Lt(u, mcols)),
                                                     hn::And(hn::Gt(v, minus1), hn::Lt(v, mrows))));
    if (hn::AllFalse(di, mi)) continue;
    // The pixel's three words: (nx, ny), (nz, x), (y, z), the first of each pair in the low half.
    const auto mbase = hn::Add(hn::Mul(v, mstep), hn::Mul(u, hn::Set(di, 3)));  // read only in mi's lanes
    const auto w0 = simd::HWY_NAMESPACE::MaskedGather32<2>(di, r.model, mbase, mi);
    const auto low16 = [&](hn::Vec<decltype(di)> w) __attribute__((always_inline)) {
      return hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(w)));
    };
    const auto high16 = [&](hn::Vec<decltype(di)> w) __attribute__((always_inline)) {
      return hn::ConvertTo(df, hn::ShiftRight<16>(w));
    };
    m = hn::And(hn::RebindMask(df, mi), hn::RebindMask(df, hn::Ne(hn::ShiftLeft<16>(w0), hn::Set(di, no_surface))));
    if (hn::AllFalse(df, m)) continue;
    *overlap += static_cast<int>(hn::CountTrue(df, m));  // a model surface to pair with, before the gates
    const auto mi_surface = hn::RebindMask(di, m);
    const auto w1 = simd::HWY_NAMESPACE::MaskedGather32<2>(di, r.model, hn::Add(mbase, hn::Set(di, 1)), mi_surface);
    const auto w2 = simd::HWY_NAMESPACE::MaskedGather32<2>(di, r.model, hn::Add(mbase, hn::Set(di, 2)), mi_surface);
    const V nx = hn::Mul(low16(w0), normal_unit), ny = hn::Mul(high16(w0), normal_unit);
    const V nz = hn::Mul(low16(w1), normal_unit);
    const V dx = hn::NegMulAdd(high16(w1), unit, hn::Sub(px, mcx));
    const V dy = hn::NegMulAdd(low16(w2), unit, hn::Sub(py, mcy));
    const V dz = hn::NegMulAdd(high16(w2), unit, hn::Sub(pz, mcz));
    m = hn::And(m, hn::Le(hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dz, dz))), hn::Set(df, r.gate2)));
    if (r.agree_n2 > 0.0f) {
      const V e = hn::MulAdd(nx, dx, hn::MulAdd(ny, dy, hn::Mul(nz, dz)));
      const V z2 = hn::Mul(vz, vz);
      const V var = hn::MulAdd(hn::Mul(hn::Set(df, r.agree_k2), z2), z2, hn::Set(df, r.agree_floor2));
      m = hn::And(m, hn::Le(hn::Mul(e, e), hn::Mul(hn::Set(df, r.agree_n2), var)));
    } else {
      V wnx, wny, wnz;
      transform(r.R_wc, nullptr, ncx, ncy, ncz, &wnx, &wny, &wnz);
      m = hn::And(m, hn::Ge(hn::MulAdd(wnx, nx, hn::MulAdd(wny, ny, hn::Mul(wnz, nz))), hn::Set(df, r.cos_gate)));
    }
    if (hn::AllFalse(df, m)) continue;
    count += static_cast<int>(hn::CountTrue(df, m));
    // Linearised about the camera centre: p' = c + R(w) (p - c) + t.
    const V ax = hn::Sub(px, hn::Set(df, r.t_wc[0])), ay = hn::Sub(py, hn::Set(df, r.t_wc[1])),
            az = hn::Sub(pz, hn::Set(df, r.t_wc[2]));
    // Each pair weighted by the inverse variance of its point-to-plane residual, sigma^2 = floor^2 +
    // (k z^2)^2 (the model's and the depth's noise; sigma_z = k z^2 for stereo and structured light
    // alike), normalised to 1 at z = 0: rows scaled by sqrt(w) = floor / sigma.
    V sw = one;
    if (r.noise_k2 > 0.0f) {
      const V z2 = hn::Mul(vz, vz);
      const V var = hn::MulAdd(hn::Mul(hn::Set(df, r.noise_k2), z2), z2, hn::Set(df, r.noise_floor2));
      sw = hn::Mul(hn::Set(df, std::sqrt(r.noise_floor2)), hn::Sqrt(hn::Div(one, var)));
    }
    const V swx = hn::Mul(sw, nx), swy = hn::Mul(sw, ny), swz = hn::Mul(sw, nz);
    const V j[6] = {hn::IfThenElseZero(m, hn::NegMulAdd(az, swy, hn::Mul(ay, swz))),
                    hn::IfThenElseZero(m, hn::NegMulAdd(ax, swz, hn::Mul(az, swx))),
                    hn::IfThenElseZero(m, hn::NegMulAdd(ay, swx, hn::Mul(ax, swy))),
                    hn::IfThenElseZero(m, swx), hn::IfThenElseZero(m, swy), hn::IfThenElseZero(m, swz)};
    const V res = hn::IfThenElseZero(m, hn::MulAdd(swx, dx, hn::MulAdd(swy, dy, hn::Mul(swz, dz))));
    int k = 0;
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b, ++k) acc[k] = hn::MulAdd(j[a], j[b], acc[k]);
    for (int a = 0; a < 6; ++a) acc[21 + a] = hn::MulAdd(j[a], res, acc[21 + a]);
    acc[27] = hn::MulAdd(res, res, acc[27]);
  }
  for (int k = 0; k < 28; ++k) sums[k] += hn::GetLane(hn::SumOfLanes(df, acc[k]));
  return count;
}

int PackModelRow(const float* vertices, const float* normals, int cols, const float centre[3], float inv_unit,
                 int32_t* words) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto cx = hn::Set(df, centre[0]), cy = hn::Set(df, centre[1]), cz = hn::Set(df, centre[2]);
  const auto vinv = hn::Set(df, inv_unit), nscale = hn::Set(df, kPackedNormalScale);
  const auto limit = hn::Set(df, 32767.0f), one = hn::Set(df, 1.0f);
  const auto low_mask = hn::Set(di, 0xFFFF), none = hn::Set(di, 0x8000);  // nx -32768, ny 0
  int x = 0;
  for (; x + n <= cols; x += n) {
    hn::Vec<decltype(df)> vx, vy, vz, nx, ny, nz;
    hn::LoadInterleaved3(df, vertices + 3 * x, vx, vy, vz);
    hn::LoadInterleaved3(df, normals + 3 * x, nx, ny, nz);
    const auto ox = hn::Mul(hn::Sub(vx, cx), vinv), oy = hn::Mul(hn::Sub(vy, cy), vinv), oz = hn::Mul(hn::Sub(vz, cz), vinv);
    // NaN fails every comparison: no vertex or no normal is no surface, as is a vertex out of range.
    const auto ok = hn::And(hn::And(hn::And(hn::Le(hn::Abs(ox), limit), hn::Le(hn::Abs(oy), limit)),
                                    hn::And(hn::Le(hn::Abs(oz), limit), hn::Le(hn::Abs(nx), one))),
                            hn::And(hn::Le(hn::Abs(ny), one), hn::Le(hn::Abs(nz), one)));
    const auto oki = hn::RebindMask(di, ok);
    auto q = [&](hn::Vec<decltype(df)> v) __attribute__((always_inline)) {
      return hn::IfThenElseZero(oki, hn::NearestInt(v));
    };
    auto pair = [&](hn::Vec<decltype(di)> lo, hn::Vec<decltype(di)> hi) __attribute__((always_inline)) {
      return hn::Or(hn::And(lo, low_mask), hn::ShiftLeft<16>(hi));
    };
    const auto w0 = hn::IfThenElse(oki, pair(q(hn::Mul(nx, nscale)), q(hn::Mul(ny, nscale))), none);
    const auto w1 = pair(q(hn::Mul(nz, nscale)), q(ox));
    const auto w2 = pair(q(oy), q(oz));
    hn::StoreInterleaved3(w0, w1, w2, di, words + 3 * x);
  }
  return x;
}

// Pixels x, x + stride, ... of an interleaved x y z row, a vector of each: stride 1 one vector of pixels,
// stride 2 two, their even lanes kept.
template <class D>
HWY_INLINE void LoadSampled(D d, const float* row, int stride, hn::Vec<D>* a, hn::Vec<D>* b, hn::Vec<D>* c) {
  if (stride == 1) {
    hn::LoadInterleaved3(d, row, *a, *b, *c);
    return;
  }
#if HWY_TARGET == HWY_SCALAR  // one lane: no pairs (and kPacksInVectors is false)
  *a = *b = *c = hn::Zero(d);
#else
  hn::Vec<D> even[3], odd[3];
  LoadPixelPairs(d, row, even, odd);
  *a = even[0];
  *b = even[1];
  *c = even[2];
#endif
}

// Whether a target packs in vectors: the scalar one has no lanes to pair up.
constexpr bool kPacksInVectors = HWY_TARGET != HWY_SCALAR;

int CountSurfaceRow(const float* normals, int cols, int stride) {
  const hn::ScalableTag<float> df;
  const int span = static_cast<int>(hn::Lanes(df)) * stride;
  int count = 0, x = 0;
  if (kPacksInVectors && (stride == 1 || stride == 2))
    for (; x + span <= cols; x += span) {
      hn::Vec<decltype(df)> nx, ny, nz;
      LoadSampled(df, normals + 3 * x, stride, &nx, &ny, &nz);
      count += static_cast<int>(hn::CountTrue(df, hn::Not(hn::IsNaN(nx))));
    }
  for (; x < cols; x += stride) count += !std::isnan(normals[3 * x]);
  return count;
}

int PackSurfaceRow(const float* vertices, const float* normals, int cols, int stride, int room, float* const out[6]) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df)), span = n * stride;
  int k = 0, x = 0;
  if (kPacksInVectors && (stride == 1 || stride == 2))
    for (; x + span <= cols; x += span) {
      hn::Vec<decltype(df)> v[6];
      LoadSampled(df, vertices + 3 * x, stride, &v[0], &v[1], &v[2]);
      LoadSampled(df, normals + 3 * x, stride, &v[3], &v[4], &v[5]);
      const auto keep = hn::Not(hn::IsNaN(v[3]));
      const int kept = static_cast<int>(hn::CountTrue(df, keep));
      if (kept == 0) continue;
      simd::HWY_NAMESPACE::CompressLanesOf(df, keep, v);
      if (k + n <= room) {
        for (int c = 0; c < 6; ++c) hn::StoreU(v[c], df, out[c] + k);
      } else {  // near the row's end: only the kept lanes
        HWY_ALIGN float lanes[HWY_MAX_BYTES / sizeof(float)];
        for (int c = 0; c < 6; ++c) {
          hn::Store(v[c], df, lanes);
          std::copy(lanes, lanes + kept, out[c] + k);
        }
      }
      k += kept;
    }
  for (; x < cols; x += stride) {
    if (std::isnan(normals[3 * x])) continue;
    for (int c = 0; c < 3; ++c) {
      out[c][k] = vertices[3 * x + c];
      out[3 + c][k] = normals[3 * x + c];
    }
    ++k;
  }
  return k;
}

}  // namespace HWY_NAMESPACE
}  // namespace fusion_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace fusion_kernels {

HWY_EXPORT(AccumulateIcpBatch);
HWY_EXPORT(PackModelRow);
HWY_EXPORT(CountSurfaceRow);
HWY_EXPORT(PackSurfaceRow);

int accumulateIcpBatch(const IcpBatch& batch, float* sums, int* overlap) {
  return HWY_DYNAMIC_DISPATCH(AccumulateIcpBatch)(batch, sums, overlap);
}

int packModelRow(const float* vertices, const float* normals, int cols, const float centre[3], float inv_unit,
                 int32_t* words) {
  return HWY_DYNAMIC_DISPATCH(PackModelRow)(vertices, normals, cols, centre, inv_unit, words);
}

int countSurfaceRow(const float* normals, int cols, int stride) {
  return HWY_DYNAMIC_DISPATCH(CountSurfaceRow)(normals, cols, stride);
}

int packSurfaceRow(const float* vertices, const float* normals, int cols, int stride, int room, float* const out[6]) {
  return HWY_DYNAMIC_DISPATCH(PackSurfaceRow)(vertices, normals, cols, stride, room, out);
}

}  // namespace fusion_kernels
}  // namespace stm
#endif  // HWY_ONCE
