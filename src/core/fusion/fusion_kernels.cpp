// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/fusion/fusion_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <limits>

#include "src/core/common/compress-inl.h"
#include "src/core/common/masked_gather-inl.h"
#include "src/core/fusion/fusion_kernels.h"
#include "src/core/fusion/pixel_pairs-inl.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace fusion_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

constexpr int kSide = 8;  // TsdfVolume::kBrickSide
constexpr float kMinDrop = 1e-3f;  // raycaster.cpp's Marcher::refine: the least fall of a usable line

// Up to 8 lanes: one brick row a vector (SSE's 4 lanes take it in two halves).
using DF = hn::CappedTag<float, kSide>;
// Up to 16 lanes: two brick rows of a z slice a vector.
using DFSlice = hn::CappedTag<float, 2 * kSide>;

void UpdateBrick(const BrickUpdate& p, const float* wx, const float* wy, const float* wz, int16_t* tsdf,
                 uint8_t* weight) {
  // A z slice of the brick (8 rows of 8 voxels, contiguous) a few whole vectors at a time: 16 voxels (two
  // rows) with AVX-512, 8 with AVX2, 4 with SSE4. The voxels' x and y are read from two tiles of the slice,
  // the same for every slice. (One row a vector left half of AVX-512's lanes idle: integration on a
  // 2-core Xeon VM took 5.0 ms a 7-Scenes frame that way.) What bounds it (perf, 2-core EPYC VM, Zen 5):
  // a third of its samples wait on the depth gather, its own latency rather than cache misses (a gather
  // from a 4096-pixel window was no faster); approximate reciprocals with a Newton step for the two
  // divisions and the square root were no faster either, nor was dropping the early-out after the gather.
  const DFSlice df;
  const hn::RebindToSigned<DFSlice> di;
  const hn::Rebind<uint8_t, DFSlice> d8;
  const hn::Rebind<int16_t, DFSlice> d16;
  const int n = static_cast<int>(hn::Lanes(df));
  constexpr int kSlice = kSide * kSide;
  HWY_ALIGN float tile_x[kSlice], tile_y[kSlice];
  for (int j = 0; j < kSide; ++j)
    for (int i = 0; i < kSide; ++i) {
      tile_x[j * kSide + i] = wx[i];
      tile_y[j * kSide + i] = wy[j];
    }
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), half = hn::Set(df, 0.5f);
  const auto near = hn::Set(df, 0.05f), inv_trunc = hn::Set(df, p.inv_trunc);
  const auto fx = hn::Set(df, p.fx), fy = hn::Set(df, p.fy), cx = hn::Set(df, p.cx), cy = hn::Set(df, p.cy);
  const auto cols = hn::Set(df, static_cast<float>(p.cols)), rows = hn::Set(df, static_cast<float>(p.rows));
  const auto stride = hn::Set(df, static_cast<float>(p.stride)), minus1 = hn::Set(df, -1.0f);
  const auto one_i = hn::Set(di, 1), max_w = hn::Set(di, static_cast<int32_t>(p.max_weight));
  // The new code rounded by adding 1.5 * 2^23, whose float steps are whole numbers: the low mantissa bits
  // are then the rounded value (|value| <= 2^22), two instructions where NearestInt's range fix-up is five
  // (AVX2). The projection is tested in floats and the pixel index converted once, for the same reason:
  // the conversions and integer range tests were a fifth of the loop's 110 instructions a vector.
  const auto magic = hn::Set(df, 12582912.0f);
  const auto magic_bits = hn::BitCast(di, magic);
  const auto scale = hn::Set(df, p.scale), inv_scale = hn::Set(df, 1.0f / p.scale);
  const auto r0 = hn::Set(df, p.R[0]), r1 = hn::Set(df, p.R[1]), r3 = hn::Set(df, p.R[3]), r4 = hn::Set(df, p.R[4]),
             r6 = hn::Set(df, p.R[6]), r7 = hn::Set(df, p.R[7]);
  for (int k = 0; k < kSide; ++k) {
    const auto bx = hn::Set(df, p.R[2] * wz[k] + p.t[0]);
    const auto by = hn::Set(df, p.R[5] * wz[k] + p.t[1]);
    const auto bz = hn::Set(df, p.R[8] * wz[k] + p.t[2]);
    for (int c = 0; c < kSlice; c += n) {
      const auto x = hn::Load(df, tile_x + c), y = hn::Load(df, tile_y + c);
      const auto pcx = hn::MulAdd(r0, x, hn::MulAdd(r1, y, bx));
      const auto pcy = hn::MulAdd(r3, x, hn::MulAdd(r4, y, by));
      const auto pcz = hn::MulAdd(r6, x, hn::MulAdd(r7, y, bz));
      auto m = hn::Gt(pcz, near);
      if (hn::AllFalse(df, m)) continue;
      const auto iz = hn::Div(one, hn::IfThenElse(m, pcz, one));
      const auto xn = hn::Mul(pcx, iz), yn = hn::Mul(pcy, iz);
      // The pixel is (u, v) truncated towards zero, as the scalar static_cast<int> the projection was
      // written with: in the image when -1 < u < cols and -1 < v < rows, and then the floors of
      // max(u, 0) and max(v, 0). The index is exact in floats (TsdfVolume::integrate bounds the image).
      const auto u = hn::MulAdd(fx, xn, hn::Add(cx, half)), v = hn::MulAdd(fy, yn, hn::Add(cy, half));
      m = hn::And(m, hn::And(hn::And(hn::Gt(u, minus1), hn::Lt(u, cols)), hn::And(hn::Gt(v, minus1), hn::Lt(v, rows))));
      if (hn::AllFalse(df, m)) continue;
      const auto pixel = hn::MulAdd(hn::Floor(hn::Max(v, zero)), stride, hn::Floor(hn::Max(u, zero)));
      const auto d = simd::HWY_NAMESPACE::MaskedGather32<2>(df, p.depth, hn::ConvertTo(di, pixel), m);
      m = hn::And(m, hn::Gt(d, zero));  // NaN fails the test
      const auto sdf = hn::Mul(hn::Sub(d, pcz), hn::Sqrt(hn::MulAdd(xn, xn, hn::MulAdd(yn, yn, one))));
      const auto behind = hn::Max(hn::Set(df, p.trunc), hn::Mul(hn::Set(df, p.behind_k), hn::Mul(d, d)));
      m = hn::And(m, hn::Ge(sdf, hn::Neg(behind)));
      if (hn::AllFalse(df, m)) continue;
      const auto t_new = hn::Max(hn::Neg(one), hn::Min(one, hn::Mul(sdf, inv_trunc)));
      int16_t* t_ptr = tsdf + k * kSlice + c;
      uint8_t* w_ptr = weight + k * kSlice + c;
      const auto code_old = hn::PromoteTo(di, hn::LoadU(d16, t_ptr));
      const auto t_old = hn::Mul(hn::ConvertTo(df, code_old), inv_scale);
      const auto w_old = hn::PromoteTo(di, hn::LoadU(d8, w_ptr));
      const auto w_old_f = hn::ConvertTo(df, w_old);
      // With w_old = 0 the never-observed value (finite) drops out: the first measurement is taken as is.
      const auto t_avg = hn::Div(hn::MulAdd(t_old, w_old_f, t_new), hn::Add(w_old_f, one));
      // t_avg * scale is exact (scale a power of two), so the sum rounds once, with or without FMA.
      const auto code_new = hn::Sub(hn::BitCast(di, hn::MulAdd(t_avg, scale, magic)), magic_bits);
      const auto mi = hn::RebindMask(di, m);
      hn::StoreU(hn::DemoteTo(d16, hn::IfThenElse(mi, code_new, code_old)), d16, t_ptr);
      hn::StoreU(hn::DemoteTo(d8, hn::IfThenElse(mi, hn::Min(max_w, hn::Add(w_old, one_i)), w_old)), d8, w_ptr);
    }
  }
}

void ClaimBricksRow(const BrickClaim& c, const float* depth_row, int v, int cols, std::vector<int>* claimed) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df);
  const auto trunc = hn::Set(df, c.trunc), inv_voxel = hn::Set(df, c.inv_voxel);
  const float yn = (static_cast<float>(v) - c.cy) * c.ify;
  // The ray (camera frame (xn, yn, 1)) in the world: R (xn, yn, 1), its y and z parts fixed for the row.
  const auto ray_bx = hn::Set(df, c.R[1] * yn + c.R[2]), ray_by = hn::Set(df, c.R[4] * yn + c.R[5]),
             ray_bz = hn::Set(df, c.R[7] * yn + c.R[8]);
  const auto lane = hn::Iota(di, 0);
  const int32_t* touched = reinterpret_cast<const int32_t*>(c.touched);
  const auto stamp = hn::Set(di, static_cast<int32_t>(c.stamp));
  const auto window = hn::Set(di, c.n), mask = hn::Set(di, c.mask), nb = hn::Set(di, c.nb);
  HWY_ALIGN int32_t found[hn::MaxLanes(di)];
  const int span = n * c.pixel_step;
  for (int u0 = 0; u0 < cols; u0 += span) {
    const auto u = hn::Add(hn::Set(di, u0), hn::Mul(lane, hn::Set(di, c.pixel_step)));
    const auto in_row = hn::Lt(u, hn::Set(di, cols));
    const auto d = hn::GatherIndex(df, depth_row, hn::IfThenElseZero(in_row, u));  // pixel 0 past the row
    auto valid = hn::And(hn::RebindMask(df, in_row), hn::Gt(d, zero));  // NaN and missing (0) fail
    if (hn::AllFalse(df, valid)) continue;
    const auto xn = hn::Mul(hn::Sub(hn::ConvertTo(df, u), hn::Set(df, c.cx)), hn::Set(df, c.ifx));
    const auto rx = hn::MulAdd(hn::Set(df, c.R[0]), xn, ray_bx), ry = hn::MulAdd(hn::Set(df, c.R[3]), xn, ray_by),
               rz = hn::MulAdd(hn::Set(df, c.R[6]), xn, ray_bz);
    const auto behind = hn::Max(trunc, hn::Mul(hn::Set(df, c.behind_k), hn::Mul(d, d)));
    const auto band = hn::Add(trunc, behind);
    const auto length = hn::Mul(band, hn::Sqrt(hn::MulAdd(xn, xn, hn::Set(df, yn * yn + 1.0f))));
    const auto samples = hn::Add(hn::ConvertTo(di, hn::Div(length, hn::Set(df, c.half_brick_m))), hn::Set(di, 2));
    const auto dz = hn::Div(band, hn::ConvertTo(df, hn::Sub(samples, hn::Set(di, 1))));
    const auto start = hn::Sub(d, trunc);
    const int most = hn::GetLane(hn::MaxOfLanes(di, hn::IfThenElseZero(hn::RebindMask(di, valid), samples)));
    for (int s = 0; s < most; ++s) {
      const auto active = hn::And(hn::RebindMask(di, valid), hn::Lt(hn::Set(di, s), samples));
      const auto along = hn::MulAdd(hn::Set(df, static_cast<float>(s)), dz, start);
      const auto gx = hn::ConvertTo(di, hn::Floor(hn::Mul(hn::MulAdd(rx, along, hn::Set(df, c.C[0])), inv_voxel)));
      const auto gy = hn::ConvertTo(di, hn::Floor(hn::Mul(hn::MulAdd(ry, along, hn::Set(df, c.C[1])), inv_voxel)));
      const auto gz = hn::ConvertTo(di, hn::Floor(hn::Mul(hn::MulAdd(rz, along, hn::Set(df, c.C[2])), inv_voxel)));
      // Inside the window: 0 <= g - origin < n per axis, as one unsigned compare each (TsdfVolume::inWindow).
      auto inside = [&](hn::Vec<decltype(di)> g, int32_t o) {
        const auto rel = hn::Sub(g, hn::Set(di, o));
        return hn::And(hn::Gt(rel, hn::Set(di, -1)), hn::Lt(rel, window));
      };
      const auto ok = hn::And(active, hn::And(inside(gx, c.origin[0]), hn::And(inside(gy, c.origin[1]), inside(gz, c.origin[2]))));
      if (hn::AllFalse(di, ok)) continue;
      auto brick = [&](hn::Vec<decltype(di)> g) { return hn::ShiftRight<3>(hn::And(g, mask)); };
      const auto ti = hn::Add(hn::Mul(hn::Add(hn::Mul(brick(gz), nb), brick(gy)), nb), brick(gx));
      const auto seen = simd::HWY_NAMESPACE::MaskedGather32<2>(di, touched, ti, ok);  // not read where not ok
      const auto fresh = hn::And(ok, hn::Ne(seen, stamp));
      if (hn::AllFalse(di, fresh)) continue;
      hn::Store(simd::HWY_NAMESPACE::CompressLanes(di, ti, fresh), di, found);  // compress-inl.h says why
      const size_t k = hn::CountTrue(di, fresh);
      for (size_t i = 0; i < k; ++i) {
        uint32_t* entry = c.touched + found[i];
        if (__atomic_exchange_n(entry, c.stamp, __ATOMIC_RELAXED) != c.stamp) claimed->push_back(found[i]);
      }
    }
  }
}

// The volume as MarchRow reads it: voxels by global index, a vector at a time.
struct VolumeLanes {
  using DF = hn::ScalableTag<float>;
  using DI = hn::RebindToSigned<DF>;
  using VF = hn::Vec<DF>;
  using VI = hn::Vec<DI>;
  using MI = hn::Mask<DI>;

  explicit VolumeLanes(const RayMarch& m)
      : base(m.tsdf_base),
        offsets(m.brick_offset),
        inv_scale(hn::Set(df, m.inv_scale)),
        gx0(hn::Set(di, m.origin[0])),
        gy0(hn::Set(di, m.origin[1])),
        gz0(hn::Set(di, m.origin[2])),
        mask(hn::Set(di, m.mask)),
        outside(hn::Set(di, ~m.mask)),
        nb(hn::Set(di, m.bricks_per_side)),
        no_brick(hn::Set(di, m.no_brick)) {}

  // The 32 bits at voxel (gx, gy, gz)'s 16, in the lanes of `want`: the voxel in the low half (x86 is
  // little-endian), in the high half the next one in storage, which is its +x neighbour unless the voxel
  // ends its brick's row (x mod 8 = 7: then the next row's first or, after a brick's last voxel, its first
  // weights, in the same struct, so always readable). *has is false where its brick is missing or outside
  // the window (and in the lanes not wanted). TsdfVolume's brickAt and voxelInBrick, for 8^3 bricks.
  VI voxelPair(VI gx, VI gy, VI gz, MI want, MI* has) const {
    // In the window: each axis's offset from the origin in [0, N), N a power of two.
    const auto off_bits = hn::Or(hn::Or(hn::Sub(gx, gx0), hn::Sub(gy, gy0)), hn::Sub(gz, gz0));
    const auto in_window = hn::And(want, hn::Eq(hn::And(off_bits, outside), hn::Zero(di)));
    const auto bx = hn::ShiftRight<3>(hn::And(gx, mask)), by = hn::ShiftRight<3>(hn::And(gy, mask));
    const auto bz = hn::ShiftRight<3>(hn::And(gz, mask));
    const auto table_index = hn::Add(hn::Mul(hn::Add(hn::Mul(bz, nb), by), nb), bx);
    const auto brick = simd::HWY_NAMESPACE::MaskedGather32<2>(di, offsets, table_index, in_window);
    *has = hn::And(in_window, hn::Ne(brick, no_brick));
    const auto seven = hn::Set(di, 7);
    const auto in_brick =
        hn::Add(hn::And(gx, seven), hn::Add(hn::ShiftLeft<3>(hn::And(gy, seven)), hn::ShiftLeft<6>(hn::And(gz, seven))));
    return simd::HWY_NAMESPACE::MaskedGather32<1>(di, reinterpret_cast<const int32_t*>(base), hn::Add(brick, in_brick), *has);
  }
  VF low(VI pair) const { return hn::Mul(hn::ConvertTo(df, hn::ShiftRight<16>(hn::ShiftLeft<16>(pair))), inv_scale); }
  VF high(VI pair) const { return hn::Mul(hn::ConvertTo(df, hn::ShiftRight<16>(pair)), inv_scale); }

  // The tsdf of voxel (gx, gy, gz) in the lanes of `want` (voxelPair's rules).
  VF voxel(VI gx, VI gy, VI gz, MI want, MI* has) const { return low(voxelPair(gx, gy, gz, want, has)); }

  // Trilinear tsdf at world points (x, y, z) / voxel, as TsdfVolume::interpolate; *ok is false unless all
  // eight neighbours were observed.
  VF trilinear(VF x, VF y, VF z, MI want, MI* ok) const {
    const auto half = hn::Set(df, 0.5f), one = hn::Set(df, 1.0f);
    const auto qx = hn::Sub(x, half), qy = hn::Sub(y, half), qz = hn::Sub(z, half);
    const auto fx0 = hn::Floor(qx), fy0 = hn::Floor(qy), fz0 = hn::Floor(qz);
    const auto ax = hn::Sub(qx, fx0), ay = hn::Sub(qy, fy0), az = hn::Sub(qz, fz0);
    const auto gx = hn::ConvertTo(di, fx0), gy = hn::ConvertTo(di, fy0), gz = hn::ConvertTo(di, fz0);
    const auto i1 = hn::Set(di, 1), seven = hn::Set(di, 7);
    // The corners in x pairs, one gather each (the lookups independent, so the gathers overlap): the
    // voxel and the next one in storage, which is its +x neighbour except where the voxel ends its
    // brick's row or the window (storage wraps there); only those lanes, one in eight, look their +x
    // neighbours up on their own. A gather a corner made the refinement a third of the ray cast; this
    // took 5 % off the ray cast with AVX2 (none with AVX-512; a scalar lookup for those lanes was slower).
    const auto apart = hn::And(want, hn::Or(hn::Eq(hn::And(gx, seven), seven), hn::Eq(hn::Sub(gx, gx0), mask)));
    VF c[8];
    MI has[8];
    for (int k = 0; k < 8; k += 2) {
      const auto pair = voxelPair(gx, (k & 2) ? hn::Add(gy, i1) : gy, (k & 4) ? hn::Add(gz, i1) : gz, want, &has[k]);
      c[k] = low(pair);
      c[k + 1] = high(pair);
      has[k + 1] = hn::AndNot(apart, has[k]);
    }
    if (!hn::AllFalse(di, apart)) {
      for (int j = 0; j < 4; ++j) {
        MI h;
        const auto v = voxel(hn::Add(gx, i1), (j & 1) ? hn::Add(gy, i1) : gy, (j & 2) ? hn::Add(gz, i1) : gz, apart, &h);
        c[2 * j + 1] = hn::IfThenElse(hn::RebindMask(df, apart), v, c[2 * j + 1]);
        has[2 * j + 1] = hn::Or(has[2 * j + 1], h);
      }
    }
    MI all = want;
    for (int k = 0; k < 8; ++k) all = hn::And(all, hn::And(has[k], hn::RebindMask(di, hn::Le(c[k], one))));
    *ok = all;
    const auto x00 = hn::MulAdd(hn::Sub(c[1], c[0]), ax, c[0]), x10 = hn::MulAdd(hn::Sub(c[3], c[2]), ax, c[2]);
    const auto x01 = hn::MulAdd(hn::Sub(c[5], c[4]), ax, c[4]), x11 = hn::MulAdd(hn::Sub(c[7], c[6]), ax, c[6]);
    const auto y0 = hn::MulAdd(hn::Sub(x10, x00), ay, x00), y1 = hn::MulAdd(hn::Sub(x11, x01), ay, x01);
    return hn::MulAdd(hn::Sub(y1, y0), az, y0);
  }

  DF df;
  DI di;
  const int16_t* base;
  const int32_t* offsets;
  VF inv_scale;
  VI gx0, gy0, gz0, mask, outside, nb, no_brick;
};

// One vector of a row's rays and the state of its march (MarchRow).
template <class DF>
struct RayLanes {
  hn::Vec<DF> vdx, vdy, vdz;  // world directions
  hn::Vec<DF> t, t_end;       // the next sample's range along the ray, and where the march stops
  hn::Vec<DF> t_prev, f_prev, t_hit, f_hit, tp_hit, fp_hit;
  hn::Mask<DF> lanes, active, have_prev, hit_any;
};

// Marches a row's rays four vectors at a time: each step of one vector waits for its two dependent
// gathers (the brick table, then the voxel) before it knows its next sample, so one vector's march is a
// chain of memory latencies (the gathers held 40 % of MarchRow's samples); the other vectors' steps,
// independent of it, fill that wait. Each vector's samples and results are those of a march on its own.
int MarchRow(const RayMarch& m, const RayRow& row, const float* hint, int width, float* t_out, float* xyz) {
  const VolumeLanes vol(m);
  const hn::ScalableTag<float> df;
  using DF = decltype(df);
  const hn::RebindToSigned<DF> di;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), minus1 = hn::Set(df, -1.0f);
  const auto nan = hn::Set(df, std::numeric_limits<float>::quiet_NaN());
  const auto ox = hn::Set(df, m.o[0]), oy = hn::Set(df, m.o[1]), oz = hn::Set(df, m.o[2]);
  const auto inv_voxel = hn::Set(df, m.inv_voxel), voxel = hn::Set(df, m.voxel);
  const auto step_unobserved = hn::Set(df, 0.8f * m.trunc), brick_m = hn::Set(df, m.brick_m);
  const auto before = hn::Set(df, m.window_before), after = hn::Set(df, m.window_after);
  const auto min_z = hn::Set(df, row.min_z), max_z = hn::Set(df, row.max_z);
  const auto ifx = hn::Set(df, row.ifx), cx = hn::Set(df, row.cx);
  const auto ry2_1 = hn::Set(df, row.ry * row.ry + 1.0f);
  const auto iota = hn::Iota(df, 0.0f);
  // The rays from column i on: camera (x, ry, 1), its length, and the world direction R * (x, ry, 1) /
  // length; the march's range around the hint. Returns whether any lane has anything to march.
  auto start = [&](int i, RayLanes<DF>* r) __attribute__((always_inline)) {
    r->lanes = hn::FirstN(df, static_cast<size_t>(width - i));
    const auto rx = hn::Mul(hn::Sub(hn::Add(iota, hn::Set(df, static_cast<float>(i))), cx), ifx);
    const auto len = hn::Sqrt(hn::MulAdd(rx, rx, ry2_1));
    const auto inv_len = hn::Div(one, len);
    r->vdx = hn::Mul(hn::MulAdd(hn::Set(df, row.R[0]), rx, hn::Set(df, row.R[1] * row.ry + row.R[2])), inv_len);
    r->vdy = hn::Mul(hn::MulAdd(hn::Set(df, row.R[3]), rx, hn::Set(df, row.R[4] * row.ry + row.R[5])), inv_len);
    r->vdz = hn::Mul(hn::MulAdd(hn::Set(df, row.R[6]), rx, hn::Set(df, row.R[7] * row.ry + row.R[8])), inv_len);
    const auto h = hn::MaskedLoad(r->lanes, df, hint + i);
    const auto th = hn::Mul(h, len);
    r->t = hn::Max(hn::Mul(min_z, len), hn::Sub(th, before));
    r->t_end = hn::Min(hn::Mul(max_z, len), hn::Add(th, after));
    r->active = hn::And(hn::And(r->lanes, hn::Gt(h, zero)), hn::Le(r->t, r->t_end));
    r->t_prev = r->f_prev = r->t_hit = r->f_hit = r->tp_hit = r->fp_hit = zero;
    r->have_prev = r->hit_any = hn::Lt(one, zero);  // all false
    return !hn::AllFalse(df, r->active);
  };
  // One sample of the active lanes. Returns whether any lane marches on.
  auto step = [&](RayLanes<DF>* r) __attribute__((always_inline)) {
    const auto gx = hn::ConvertTo(di, hn::Floor(hn::Mul(hn::MulAdd(r->vdx, r->t, ox), inv_voxel)));
    const auto gy = hn::ConvertTo(di, hn::Floor(hn::Mul(hn::MulAdd(r->vdy, r->t, oy), inv_voxel)));
    const auto gz = hn::ConvertTo(di, hn::Floor(hn::Mul(hn::MulAdd(r->vdz, r->t, oz), inv_voxel)));
    hn::Mask<decltype(di)> has_i;
    const auto f = vol.voxel(gx, gy, gz, hn::RebindMask(di, r->active), &has_i);
    const auto has = hn::RebindMask(df, has_i);
    const auto observed = hn::And(has, hn::Le(f, one));
    const auto negative = hn::And(observed, hn::Lt(f, zero));
    const auto hit = hn::And(negative, r->have_prev);
    r->hit_any = hn::Or(r->hit_any, hit);
    r->t_hit = hn::IfThenElse(hit, r->t, r->t_hit);
    r->f_hit = hn::IfThenElse(hit, f, r->f_hit);
    r->tp_hit = hn::IfThenElse(hit, r->t_prev, r->tp_hit);
    r->fp_hit = hn::IfThenElse(hit, r->f_prev, r->fp_hit);
    r->active = hn::AndNot(negative, r->active);  // a hit, or the back of a surface: done either way
    r->have_prev = hn::AndNot(negative, observed);
    r->t_prev = hn::IfThenElse(r->have_prev, r->t, r->t_prev);
    r->f_prev = hn::IfThenElse(r->have_prev, f, r->f_prev);
    const auto step_m = hn::IfThenElse(
        has, hn::IfThenElse(observed, hn::Max(voxel, hn::Mul(f, step_unobserved)), step_unobserved), brick_m);
    r->t = hn::Add(r->t, step_m);
    r->active = hn::And(r->active, hn::Le(r->t, r->t_end));
    return !hn::AllFalse(df, r->active);
  };
  // The crossings of the rays from column i on, stored; returns how many there are.
  auto finish = [&](int i, const RayLanes<DF>& r) __attribute__((always_inline)) {
    auto crossing = minus1;
    int found = 0;
    if (!hn::AllFalse(df, r.hit_any)) {
      // The trilinear tsdf at the two samples around each crossing (KinFu's refinement).
      const auto want = hn::RebindMask(di, r.hit_any);
      hn::Mask<decltype(di)> ok_prev, ok_hit;
      const auto fi_prev = vol.trilinear(hn::Mul(hn::MulAdd(r.vdx, r.tp_hit, ox), inv_voxel),
                                         hn::Mul(hn::MulAdd(r.vdy, r.tp_hit, oy), inv_voxel),
                                         hn::Mul(hn::MulAdd(r.vdz, r.tp_hit, oz), inv_voxel), want, &ok_prev);
      const auto fi_hit = vol.trilinear(hn::Mul(hn::MulAdd(r.vdx, r.t_hit, ox), inv_voxel),
                                        hn::Mul(hn::MulAdd(r.vdy, r.t_hit, oy), inv_voxel),
                                        hn::Mul(hn::MulAdd(r.vdz, r.t_hit, oz), inv_voxel), want, &ok_hit);
      // The interpolated values need not bracket zero themselves: the march's samples are the values of
      // the voxels the points fall in, not the field's at the points. The line through them meets zero
      // near the samples all the same, and is taken unless it falls by no more than kMinDrop or meets zero
      // more than a step outside them; else the samples' own crossing (Marcher::refine is the same rule).
      const auto drop = hn::Sub(fi_prev, fi_hit);
      const auto tri_ok = hn::And(hn::RebindMask(df, hn::And(ok_prev, ok_hit)), hn::Gt(drop, hn::Set(df, kMinDrop)));
      const auto share = hn::Div(fi_prev, hn::IfThenElse(tri_ok, drop, one));  // of the step from t_prev
      const auto use = hn::And(tri_ok, hn::And(hn::Gt(share, minus1), hn::Lt(share, hn::Set(df, 2.0f))));
      const auto t_line = hn::MulAdd(hn::Sub(r.t_hit, r.tp_hit), share, r.tp_hit);
      const auto t_samples = hn::MulAdd(
          hn::Sub(r.t_hit, r.tp_hit), hn::Div(r.fp_hit, hn::IfThenElse(r.hit_any, hn::Sub(r.fp_hit, r.f_hit), one)),
          r.tp_hit);
      // fp_hit - f_hit > 0 on every hit lane (the samples bracket zero); elsewhere the result is discarded.
      crossing = hn::IfThenElse(r.hit_any, hn::IfThenElse(use, t_line, t_samples), minus1);
      found = static_cast<int>(hn::CountTrue(df, r.hit_any));
    }
    hn::BlendedStore(crossing, r.lanes, df, t_out + i);
    const auto px = hn::IfThenElse(r.hit_any, hn::MulAdd(r.vdx, crossing, ox), nan);
    const auto py = hn::IfThenElse(r.hit_any, hn::MulAdd(r.vdy, crossing, oy), nan);
    const auto pz = hn::IfThenElse(r.hit_any, hn::MulAdd(r.vdz, crossing, oz), nan);
    if (i + n <= width) {
      hn::StoreInterleaved3(px, py, pz, df, xyz + 3 * i);
    } else {  // the row's last, partial vector
      HWY_ALIGN float bx[HWY_MAX_BYTES / sizeof(float)], by[HWY_MAX_BYTES / sizeof(float)], bz[HWY_MAX_BYTES / sizeof(float)];
      hn::Store(px, df, bx);
      hn::Store(py, df, by);
      hn::Store(pz, df, bz);
      for (int k = 0; i + k < width; ++k) {
        xyz[3 * (i + k)] = bx[k];
        xyz[3 * (i + k) + 1] = by[k];
        xyz[3 * (i + k) + 2] = bz[k];
      }
    }
    return found;
  };
  int hits = 0;
  constexpr int kBatches = 4;  // 2 took 10 % longer on AVX2, 3 about as long
  RayLanes<DF> r[kBatches] = {};
  for (int i = 0; i < width; i += kBatches * n) {
    bool march[kBatches];
    bool any = false;
    for (int k = 0; k < kBatches; ++k) any |= march[k] = i + k * n < width && start(i + k * n, &r[k]);
    while (any) {
      any = false;
      for (int k = 0; k < kBatches; ++k)
        if (march[k]) any |= march[k] = step(&r[k]);
    }
    for (int k = 0; k < kBatches && i + k * n < width; ++k) hits += finish(i + k * n, r[k]);
  }
  return hits;
}

// One axis of computeNormalMap's difference (depth_pyramid.cpp's axisDifference, lane-wise): central where
// both neighbours are within the edge and neither is more than twice as far as the other, else the nearer
// one-sided difference; ok is false where neither neighbour qualifies. A NaN vertex makes its squared
// length NaN, which fails every comparison.
template <class D, class V>
void AxisDifference(D df, V px, V py, V pz, V cx, V cy, V cz, V nx, V ny, V nz, V edge2, V* dx, V* dy, V* dz,
                    hn::Mask<D>* ok) {
  const V bx = hn::Sub(cx, px), by = hn::Sub(cy, py), bz = hn::Sub(cz, pz);
  const V ax = hn::Sub(nx, cx), ay = hn::Sub(ny, cy), az = hn::Sub(nz, cz);
  const V b2 = hn::MulAdd(bx, bx, hn::MulAdd(by, by, hn::Mul(bz, bz)));
  const V a2 = hn::MulAdd(ax, ax, hn::MulAdd(ay, ay, hn::Mul(az, az)));
  const auto b_ok = hn::Le(b2, edge2), a_ok = hn::Le(a2, edge2);
  const V four = hn::Set(df, 4.0f);
  const auto central = hn::And(hn::And(b_ok, a_ok), hn::And(hn::Le(a2, hn::Mul(four, b2)), hn::Le(b2, hn::Mul(four, a2))));
  const auto back = hn::And(b_ok, hn::Or(hn::Not(a_ok), hn::Lt(b2, a2)));
  *dx = hn::IfThenElse(central, hn::Sub(nx, px), hn::IfThenElse(back, bx, ax));
  *dy = hn::IfThenElse(central, hn::Sub(ny, py), hn::IfThenElse(back, by, ay));
  *dz = hn::IfThenElse(central, hn::Sub(nz, pz), hn::IfThenElse(back, bz, az));
  *ok = hn::Or(b_ok, a_ok);
}

int NormalRow(const float* up, const float* row, const float* down, int cols, const float viewpoint[3],
              float max_edge_sq, float* normals) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), nan = hn::Set(df, std::numeric_limits<float>::quiet_NaN());
  const auto vx = hn::Set(df, viewpoint[0]), vy = hn::Set(df, viewpoint[1]), vz = hn::Set(df, viewpoint[2]);
  const auto edge2 = hn::Set(df, max_edge_sq);
  int x = 1;
  for (; x + n < cols; x += n) {  // neighbours from x - 1 to x + n, the last one cols - 1
    hn::Vec<decltype(df)> cx, cy, cz, lx, ly, lz, rx, ry, rz, ux, uy, uz, dx, dy, dz;
    hn::LoadInterleaved3(df, row + 3 * x, cx, cy, cz);
    hn::LoadInterleaved3(df, row + 3 * (x - 1), lx, ly, lz);
    hn::LoadInterleaved3(df, row + 3 * (x + 1), rx, ry, rz);
    hn::LoadInterleaved3(df, up + 3 * x, ux, uy, uz);
    hn::LoadInterleaved3(df, down + 3 * x, dx, dy, dz);
    hn::Vec<decltype(df)> ax, ay, az, bx, by, bz;
    hn::Mask<decltype(df)> ok_a, ok_b;
    AxisDifference(df, lx, ly, lz, cx, cy, cz, rx, ry, rz, edge2, &ax, &ay, &az, &ok_a);
    AxisDifference(df, ux, uy, uz, cx, cy, cz, dx, dy, dz, edge2, &bx, &by, &bz, &ok_b);
    const auto nx = hn::NegMulAdd(az, by, hn::Mul(ay, bz));
    const auto ny = hn::NegMulAdd(ax, bz, hn::Mul(az, bx));
    const auto nz = hn::NegMulAdd(ay, bx, hn::Mul(ax, by));
    const auto len2 = hn::MulAdd(nx, nx, hn::MulAdd(ny, ny, hn::Mul(nz, nz)));
    const auto ok = hn::And(hn::And(ok_a, ok_b), hn::Gt(len2, zero));
    const auto toward = hn::MulAdd(nx, hn::Sub(vx, cx), hn::MulAdd(ny, hn::Sub(vy, cy), hn::Mul(nz, hn::Sub(vz, cz))));
    // Unit length, with the sign that faces the viewpoint; a division, not the approximate rsqrt.
    auto scale = hn::Div(hn::Set(df, 1.0f), hn::Sqrt(hn::IfThenElse(ok, len2, hn::Set(df, 1.0f))));
    scale = hn::IfThenElse(hn::Lt(toward, zero), hn::Neg(scale), scale);
    scale = hn::IfThenElse(ok, scale, nan);
    hn::StoreInterleaved3(hn::Mul(nx, scale), hn::Mul(ny, scale), hn::Mul(nz, scale), df, normals + 3 * x);
  }
  return x;
}

int VertexRow(const float* depth, int cols, float ifx, float cx, float ry, float* xyz) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), nan = hn::Set(df, std::numeric_limits<float>::quiet_NaN());
  const auto vifx = hn::Set(df, ifx), vcx = hn::Set(df, cx), vry = hn::Set(df, ry);
  int x = 0;
  for (; x + n <= cols; x += n) {
    const auto d = hn::LoadU(df, depth + x);
    const auto valid = hn::Gt(d, zero);  // NaN fails
    // The scalar loop's order of operations, so that the maps are the same to the bit.
    const auto px = hn::Mul(hn::Mul(hn::Sub(hn::Iota(df, static_cast<float>(x)), vcx), vifx), d);
    hn::StoreInterleaved3(hn::IfThenElse(valid, px, nan), hn::IfThenElse(valid, hn::Mul(vry, d), nan),
                          hn::IfThenElse(valid, d, nan), df, xyz + 3 * x);
  }
  return x;
}

int DownsampleDepthRow(const float* row0, const float* row1, int half_cols, float gate, float* out) {
  const hn::ScalableTag<float> df;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), vgate = hn::Set(df, gate);
  int x = 0;
  for (; x + n <= half_cols; x += n) {
    hn::Vec<decltype(df)> p[4];
    hn::LoadInterleaved2(df, row0 + 2 * x, p[0], p[1]);
    hn::LoadInterleaved2(df, row1 + 2 * x, p[2], p[3]);
    // The scalar loop's tests as written: "d <= 0" skips (a NaN does not), the first pixel not skipped is
    // the reference, and a pixel more than the gate from it is skipped (a NaN difference is not).
    hn::Mask<decltype(df)> valid[4];
    for (int k = 0; k < 4; ++k) valid[k] = hn::Not(hn::Le(p[k], zero));
    const auto ref = hn::IfThenElse(valid[0], p[0], hn::IfThenElse(valid[1], p[1], hn::IfThenElse(valid[2], p[2], p[3])));
    auto sum = zero, count = zero;
    for (int k = 0; k < 4; ++k) {
      const auto in = hn::AndNot(hn::Gt(hn::Abs(hn::Sub(p[k], ref)), vgate), valid[k]);
      sum = hn::Add(sum, hn::IfThenElseZero(in, p[k]));  // adding 0 for a skipped pixel changes no bit
      count = hn::Add(count, hn::IfThenElseZero(in, one));
    }
    const auto any = hn::Gt(count, zero);
    hn::StoreU(hn::IfThenElseZero(any, hn::Div(sum, hn::IfThenElse(any, count, one))), df, out + x);
  }
  return x;
}

int DownsampleVertexRow(const float* row0, const float* row1, int half_cols, float* out) {
#if HWY_TARGET == HWY_SCALAR  // one lane: no pixel pairs to split
  (void)row0;
  (void)row1;
  (void)half_cols;
  (void)out;
  return 0;
#else
  const hn::ScalableTag<float> df;
  using V = hn::Vec<decltype(df)>;
  const int n = static_cast<int>(hn::Lanes(df));
  const auto zero = hn::Zero(df), one = hn::Set(df, 1.0f), nan = hn::Set(df, std::numeric_limits<float>::quiet_NaN());
  int x = 0;
  for (; x + n <= half_cols; x += n) {
    // The block's four vertices in the scalar loop's order: row 0 left, right, row 1 left, right.
    V p[4][3];
    LoadPixelPairs(df, row0 + 6 * x, p[0], p[1]);
    LoadPixelPairs(df, row1 + 6 * x, p[2], p[3]);
    V sum[3] = {zero, zero, zero}, count = zero;
    for (int k = 0; k < 4; ++k) {
      const auto valid = hn::Not(hn::IsNaN(p[k][0]));
      for (int c = 0; c < 3; ++c) sum[c] = hn::Add(sum[c], hn::IfThenElseZero(valid, p[k][c]));  // + 0: no bit changes
      count = hn::Add(count, hn::IfThenElseZero(valid, one));
    }
    const auto any = hn::Gt(count, zero);
    const V scale = hn::Div(one, hn::IfThenElse(any, count, one));
    hn::StoreInterleaved3(hn::IfThenElse(any, hn::Mul(sum[0], scale), nan), hn::IfThenElse(any, hn::Mul(sum[1], scale), nan),
                          hn::IfThenElse(any, hn::Mul(sum[2], scale), nan), df, out + 3 * x);
  }
  return x;
#endif
}

}  // namespace HWY_NAMESPACE
}  // namespace fusion_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace fusion_kernels {

HWY_EXPORT(UpdateBrick);
HWY_EXPORT(ClaimBricksRow);
HWY_EXPORT(MarchRow);
HWY_EXPORT(NormalRow);
HWY_EXPORT(VertexRow);
HWY_EXPORT(DownsampleDepthRow);
HWY_EXPORT(DownsampleVertexRow);

int marchRow(const RayMarch& m, const RayRow& row, const float* hint, int width, float* t, float* xyz) {
  return HWY_DYNAMIC_DISPATCH(MarchRow)(m, row, hint, width, t, xyz);
}

void claimBricksRow(const BrickClaim& c, const float* depth_row, int v, int cols, std::vector<int>* claimed) {
  HWY_DYNAMIC_DISPATCH(ClaimBricksRow)(c, depth_row, v, cols, claimed);
}

void updateBrick(const BrickUpdate& p, const float* wx, const float* wy, const float* wz, int16_t* tsdf,
                 uint8_t* weight) {
  HWY_DYNAMIC_DISPATCH(UpdateBrick)(p, wx, wy, wz, tsdf, weight);
}

int normalRow(const float* up, const float* row, const float* down, int cols, const float viewpoint[3],
              float max_edge_sq, float* normals) {
  return HWY_DYNAMIC_DISPATCH(NormalRow)(up, row, down, cols, viewpoint, max_edge_sq, normals);
}

int vertexRow(const float* depth, int cols, float ifx, float cx, float ry, float* xyz) {
  return HWY_DYNAMIC_DISPATCH(VertexRow)(depth, cols, ifx, cx, ry, xyz);
}

int downsampleDepthRow(const float* row0, const float* row1, int half_cols, float gate, float* out) {
  return HWY_DYNAMIC_DISPATCH(DownsampleDepthRow)(row0, row1, half_cols, gate, out);
}

int downsampleVertexRow(const float* row0, const float* row1, int half_cols, float* out) {
  return HWY_DYNAMIC_DISPATCH(DownsampleVertexRow)(row0, row1, half_cols, out);
}

}  // namespace fusion_kernels
}  // namespace stm
#endif
