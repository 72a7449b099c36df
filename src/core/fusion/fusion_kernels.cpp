// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/fusion/fusion_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include "src/core/fusion/fusion_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace fusion_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr int kSide = 8;  // TsdfVolume::kBrickSide

// Up to 8 lanes: one brick row a vector (SSE's 4 lanes take it in two halves).
using DF = hn::CappedTag<float, kSide>;

void UpdateBrick(const BrickUpdate& p, const float* wx, const float* wy, const float* wz, float* tsdf,
                 uint8_t* weight) {
  const DF df;
  const hn::RebindToSigned<DF> di;
  const hn::Rebind<uint8_t, DF> d8;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const auto near = hn::Set(df, 0.05f), minus_trunc = hn::Set(df, -p.trunc), inv_trunc = hn::Set(df, p.inv_trunc);
  const auto fx = hn::Set(df, p.fx), fy = hn::Set(df, p.fy), cx = hn::Set(df, p.cx), cy = hn::Set(df, p.cy);
  const auto cols = hn::Set(di, p.cols), rows = hn::Set(di, p.rows), stride = hn::Set(di, p.stride);
  const auto minus1 = hn::Set(di, -1);
  const auto max_w = hn::Set(df, p.max_weight);
  for (int k = 0; k < kSide; ++k)
    for (int j = 0; j < kSide; ++j) {
      const float bx = p.R[1] * wy[j] + p.R[2] * wz[k] + p.t[0];
      const float by = p.R[4] * wy[j] + p.R[5] * wz[k] + p.t[1];
      const float bz = p.R[7] * wy[j] + p.R[8] * wz[k] + p.t[2];
      const int row0 = (k * kSide + j) * kSide;
      for (int i = 0; i < kSide; i += n) {
        const auto x = hn::LoadU(df, wx + i);
        const auto pcx = hn::MulAdd(hn::Set(df, p.R[0]), x, hn::Set(df, bx));
        const auto pcy = hn::MulAdd(hn::Set(df, p.R[3]), x, hn::Set(df, by));
        const auto pcz = hn::MulAdd(hn::Set(df, p.R[6]), x, hn::Set(df, bz));
        auto m = hn::Gt(pcz, near);
        if (hn::AllFalse(df, m)) continue;
        const auto iz = hn::Div(one, hn::IfThenElse(m, pcz, one));
        const auto xn = hn::Mul(pcx, iz), yn = hn::Mul(pcy, iz);
        // Truncation towards zero, as the scalar static_cast<int> the projection was written with.
        const auto u = hn::ConvertTo(di, hn::MulAdd(fx, xn, hn::Add(cx, half)));
        const auto v = hn::ConvertTo(di, hn::MulAdd(fy, yn, hn::Add(cy, half)));
        auto mi = hn::And(hn::RebindMask(di, m), hn::And(hn::And(hn::Gt(u, minus1), hn::Lt(u, cols)),
                                                         hn::And(hn::Gt(v, minus1), hn::Lt(v, rows))));
        if (hn::AllFalse(di, mi)) continue;
        const auto index = hn::IfThenElseZero(mi, hn::Add(hn::Mul(v, stride), u));
        const auto d = hn::GatherIndex(df, p.depth, index);
        m = hn::And(hn::RebindMask(df, mi), hn::Gt(d, zero));  // NaN fails the test
        const auto sdf = hn::Mul(hn::Sub(d, pcz), hn::Sqrt(hn::MulAdd(xn, xn, hn::MulAdd(yn, yn, one))));
        m = hn::And(m, hn::Ge(sdf, minus_trunc));
        if (hn::AllFalse(df, m)) continue;
        const auto t_new = hn::Min(one, hn::Mul(sdf, inv_trunc));
        float* t_ptr = tsdf + row0 + i;
        uint8_t* w_ptr = weight + row0 + i;
        const auto t_old = hn::LoadU(df, t_ptr);
        const auto w_old = hn::ConvertTo(df, hn::PromoteTo(di, hn::LoadU(d8, w_ptr)));
        // With w_old = 0 the never-observed value (finite) drops out: the first measurement is taken as is.
        const auto t_avg = hn::Div(hn::MulAdd(t_old, w_old, t_new), hn::Add(w_old, one));
        const auto w_new = hn::Min(max_w, hn::Add(w_old, one));
        hn::StoreU(hn::IfThenElse(m, t_avg, t_old), df, t_ptr);
        hn::StoreU(hn::DemoteTo(d8, hn::ConvertTo(di, hn::IfThenElse(m, w_new, w_old))), d8, w_ptr);
      }
    }
}

int AccumulateIcpRow(const IcpRow& r, float* sums) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  using V = hn::Vec<decltype(df)>;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const auto minus1 = hn::Set(di, -1);
  const auto mcols = hn::Set(di, r.model_cols), mrows = hn::Set(di, r.model_rows), mstep = hn::Set(di, r.model_step);
  auto transform = [&](const float* R, const float* t, V x, V y, V z, V* ox, V* oy, V* oz) {
    *ox = hn::MulAdd(hn::Set(df, R[0]), x, hn::MulAdd(hn::Set(df, R[1]), y, hn::MulAdd(hn::Set(df, R[2]), z, hn::Set(df, t ? t[0] : 0.0f))));
    *oy = hn::MulAdd(hn::Set(df, R[3]), x, hn::MulAdd(hn::Set(df, R[4]), y, hn::MulAdd(hn::Set(df, R[5]), z, hn::Set(df, t ? t[1] : 0.0f))));
    *oz = hn::MulAdd(hn::Set(df, R[6]), x, hn::MulAdd(hn::Set(df, R[7]), y, hn::MulAdd(hn::Set(df, R[8]), z, hn::Set(df, t ? t[2] : 0.0f))));
  };
  V acc[28];
  for (V& a : acc) a = zero;
  int count = 0;
  const int used = (r.cols + r.stride - 1) / r.stride;  // pixels 0, stride, 2 stride, ...
  for (int k0 = 0; k0 < used; k0 += n) {
    const auto lane = hn::Add(hn::Iota(di, 0), hn::Set(di, k0));
    const auto in_row = hn::Lt(lane, hn::Set(di, used));
    const auto base = hn::IfThenElseZero(in_row, hn::Mul(lane, hn::Set(di, 3 * r.stride)));
    const auto base1 = hn::Add(base, hn::Set(di, 1)), base2 = hn::Add(base, hn::Set(di, 2));
    const V ncx = hn::GatherIndex(df, r.normals, base);
    auto m = hn::And(hn::RebindMask(df, in_row), hn::Eq(ncx, ncx));  // not NaN
    if (hn::AllFalse(df, m)) continue;
    const V ncy = hn::GatherIndex(df, r.normals, base1), ncz = hn::GatherIndex(df, r.normals, base2);
    const V vx = hn::GatherIndex(df, r.vertices, base), vy = hn::GatherIndex(df, r.vertices, base1),
            vz = hn::GatherIndex(df, r.vertices, base2);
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
    const auto mbase = hn::IfThenElseZero(mi, hn::Add(hn::Mul(v, mstep), hn::Mul(u, hn::Set(di, 3))));
    const auto mbase1 = hn::Add(mbase, hn::Set(di, 1)), mbase2 = hn::Add(mbase, hn::Set(di, 2));
    const V nx = hn::GatherIndex(df, r.model_normals, mbase);
    m = hn::And(hn::RebindMask(df, mi), hn::Eq(nx, nx));
    if (hn::AllFalse(df, m)) continue;
    const V ny = hn::GatherIndex(df, r.model_normals, mbase1), nz = hn::GatherIndex(df, r.model_normals, mbase2);
    const V dx = hn::Sub(px, hn::GatherIndex(df, r.model_vertices, mbase));
    const V dy = hn::Sub(py, hn::GatherIndex(df, r.model_vertices, mbase1));
    const V dz = hn::Sub(pz, hn::GatherIndex(df, r.model_vertices, mbase2));
    m = hn::And(m, hn::Le(hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dz, dz))), hn::Set(df, r.gate2)));
    V wnx, wny, wnz;
    transform(r.R_wc, nullptr, ncx, ncy, ncz, &wnx, &wny, &wnz);
    m = hn::And(m, hn::Ge(hn::MulAdd(wnx, nx, hn::MulAdd(wny, ny, hn::Mul(wnz, nz))), hn::Set(df, r.cos_gate)));
    if (hn::AllFalse(df, m)) continue;
    count += static_cast<int>(hn::CountTrue(df, m));
    // Linearised about the camera centre: p' = c + R(w) (p - c) + t.
    const V ax = hn::Sub(px, hn::Set(df, r.t_wc[0])), ay = hn::Sub(py, hn::Set(df, r.t_wc[1])),
            az = hn::Sub(pz, hn::Set(df, r.t_wc[2]));
    const V j[6] = {hn::IfThenElseZero(m, hn::NegMulAdd(az, ny, hn::Mul(ay, nz))),
                    hn::IfThenElseZero(m, hn::NegMulAdd(ax, nz, hn::Mul(az, nx))),
                    hn::IfThenElseZero(m, hn::NegMulAdd(ay, nx, hn::Mul(ax, ny))),
                    hn::IfThenElseZero(m, nx), hn::IfThenElseZero(m, ny), hn::IfThenElseZero(m, nz)};
    const V res = hn::IfThenElseZero(m, hn::MulAdd(nx, dx, hn::MulAdd(ny, dy, hn::Mul(nz, dz))));
    int k = 0;
    for (int a = 0; a < 6; ++a)
      for (int b = a; b < 6; ++b, ++k) acc[k] = hn::MulAdd(j[a], j[b], acc[k]);
    for (int a = 0; a < 6; ++a) acc[21 + a] = hn::MulAdd(j[a], res, acc[21 + a]);
    acc[27] = hn::MulAdd(res, res, acc[27]);
  }
  for (int k = 0; k < 28; ++k) sums[k] += hn::GetLane(hn::SumOfLanes(df, acc[k]));
  return count;
}

}  // namespace HWY_NAMESPACE
}  // namespace fusion_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace fusion_kernels {

HWY_EXPORT(UpdateBrick);
HWY_EXPORT(AccumulateIcpRow);

int accumulateIcpRow(const IcpRow& row, float* sums) { return HWY_DYNAMIC_DISPATCH(AccumulateIcpRow)(row, sums); }

void updateBrick(const BrickUpdate& p, const float* wx, const float* wy, const float* wz, float* tsdf,
                 uint8_t* weight) {
  HWY_DYNAMIC_DISPATCH(UpdateBrick)(p, wx, wy, wz, tsdf, weight);
}

}  // namespace fusion_kernels
}  // namespace stm
#endif
