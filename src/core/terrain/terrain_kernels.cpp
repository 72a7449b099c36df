// Highway's dynamic dispatch: this file is compiled once per target by foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "src/core/terrain/terrain_kernels.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep

#include <hwy/highway.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "src/core/common/compress-inl.h"
#include "src/core/terrain/terrain_kernels.h"

HWY_BEFORE_NAMESPACE();
namespace stm {
namespace terrain_kernels {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using simd::HWY_NAMESPACE::CompressLanesOf;  // compress-inl.h: not Highway 1.0.3's per-call table

// How a cloud's points lie in memory, which decides how a vector of them is loaded. Gathers are the
// general case, but they are slow on many of Intel's cores since the microcode fix for Gather Data
// Sampling (Skylake to Ice Lake; several times slower in microbenchmarks), and the clouds this package sees are
// packed: PCL's 16-byte points, a 12-byte xyz array, and the mapping's 24-byte points with their normal
// after the xyz. Those are loaded as whole vectors and deinterleaved in registers.
enum class Layout { kGather, kXyz12, kXyz16, kXyzNormal24 };

// One vector of points from `base` (lane k at base + k * step bytes), for kGather.
template <class DF, class VI>
HWY_INLINE void GatherPoints(DF df, const uint8_t* base, VI offsets, hn::Vec<DF>* x, hn::Vec<DF>* y, hn::Vec<DF>* z) {
  // PointCloud2 fields carry no alignment promise; gathers do not need one.
  const float* f = reinterpret_cast<const float*>(base);
  *x = hn::GatherOffset(df, f, offsets);
  *y = hn::GatherOffset(df, f + 1, offsets);
  *z = hn::GatherOffset(df, f + 2, offsets);
}

// One vector of points and, for kXyzNormal24, their normals (which are then the floats after each xyz).
template <Layout L, class DF>
HWY_INLINE void LoadPoints(DF df, const uint8_t* xyz, const uint8_t* normals, size_t step, hn::Vec<DF>* x,
                           hn::Vec<DF>* y, hn::Vec<DF>* z, hn::Vec<DF>* nx, hn::Vec<DF>* ny, hn::Vec<DF>* nz) {
  const float* f = reinterpret_cast<const float*>(xyz);
  if (L == Layout::kXyz12) {
    hn::LoadInterleaved3(df, f, *x, *y, *z);
  } else if (L == Layout::kXyz16) {
    hn::Vec<DF> w;
    hn::LoadInterleaved4(df, f, *x, *y, *z, w);
  } else if (L == Layout::kXyzNormal24) {
#if HWY_TARGET != HWY_SCALAR  // one lane: no halves to concatenate, so BucketPoints gathers
    // Six floats a point: deinterleaved by three, lane pairs hold (x, nx), (y, ny) and (z, nz) of one
    // point; the even lanes of the two halves are the points', the odd lanes the normals'.
    const size_t n = hn::Lanes(df);
    hn::Vec<DF> a0, b0, c0, a1, b1, c1;
    hn::LoadInterleaved3(df, f, a0, b0, c0);
    hn::LoadInterleaved3(df, f + 3 * n, a1, b1, c1);
    *x = hn::ConcatEven(df, a1, a0);
    *y = hn::ConcatEven(df, b1, b0);
    *z = hn::ConcatEven(df, c1, c0);
    *nx = hn::ConcatOdd(df, a1, a0);
    *ny = hn::ConcatOdd(df, b1, b0);
    *nz = hn::ConcatOdd(df, c1, c0);
#endif
  } else {
    const hn::RebindToSigned<DF> di;
    const auto offsets = hn::Mul(hn::Iota(di, 0), hn::Set(di, static_cast<int32_t>(step)));
    GatherPoints(df, xyz, offsets, x, y, z);
    if (normals) GatherPoints(df, normals, offsets, nx, ny, nz);
  }
}

template <Layout L>
size_t BucketBlock(const uint8_t* xyz, const uint8_t* normals, const uint8_t* drop, size_t drop_step, size_t step,
                   const PointTransform& p, BandBucket* buckets) {
  const hn::ScalableTag<float> df;
  const hn::RebindToSigned<decltype(df)> di;
  hn::Vec<decltype(df)> x, y, z, nx, ny, nz;
  LoadPoints<L>(df, xyz, normals, step, &x, &y, &z, &nx, &ny, &nz);
  // Finite iff the sum is (inf - inf and NaN are NaN).
  const auto sum = hn::Add(hn::Add(x, y), z);
  auto valid = hn::RebindMask(di, hn::Eq(hn::Sub(sum, sum), hn::Zero(df)));
  auto row = [&](int r, float t) {
    return hn::MulAdd(hn::Set(df, p.R[3 * r]), x,
                      hn::MulAdd(hn::Set(df, p.R[3 * r + 1]), y, hn::MulAdd(hn::Set(df, p.R[3 * r + 2]), z, hn::Set(df, t))));
  };
  const auto qx = row(0, p.t[0]), qy = row(1, p.t[1]), qz = row(2, p.t[2]);
  const auto inv = hn::Set(df, p.grid.inv_resolution);
  // Floor, then to int: NaN and far points give garbage indices, which the masks drop.
  const auto ix = hn::Sub(hn::ConvertTo(di, hn::Floor(hn::Mul(qx, inv))), hn::Set(di, p.grid.corner_x));
  const auto iy = hn::Sub(hn::ConvertTo(di, hn::Floor(hn::Mul(qy, inv))), hn::Set(di, p.grid.corner_y));
  const auto minus1 = hn::Set(di, -1), cx = hn::Set(di, p.grid.cells_x), cy = hn::Set(di, p.grid.cells_y);
  valid = hn::And(valid, hn::And(hn::And(hn::Gt(ix, minus1), hn::Lt(ix, cx)), hn::And(hn::Gt(iy, minus1), hn::Lt(iy, cy))));
  auto sx = hn::Add(ix, hn::Set(di, p.grid.storage_x0)), sy = hn::Add(iy, hn::Set(di, p.grid.storage_y0));
  sx = hn::IfThenElse(hn::Lt(sx, cx), sx, hn::Sub(sx, cx));
  sy = hn::IfThenElse(hn::Lt(sy, cy), sy, hn::Sub(sy, cy));
  const auto cell = hn::Add(hn::Mul(sy, cx), sx);
  size_t steep = 0;
  if (normals) {
    // |n_z| in the grid: the model's normals face the camera, up or down does not matter here.
    const auto up = hn::Abs(hn::MulAdd(hn::Set(df, p.up[0]), nx, hn::MulAdd(hn::Set(df, p.up[1]), ny, hn::Mul(hn::Set(df, p.up[2]), nz))));
    const auto flat = hn::RebindMask(di, hn::Ge(up, hn::Set(df, p.min_normal_z)));
    auto keep = flat;
    if (drop && drop_step == 1) {  // one byte a point, in a row: widened from a quarter vector
      const hn::Rebind<uint8_t, decltype(di)> d8;
      keep = hn::And(keep, hn::Eq(hn::PromoteTo(di, hn::LoadU(d8, drop)), hn::Zero(di)));
    } else if (drop) {  // drop_step apart: no gather for bytes, so through a lane buffer
      HWY_ALIGN int32_t marks[hn::MaxLanes(di)];
      for (size_t k = 0; k < hn::Lanes(di); ++k) marks[k] = drop[k * drop_step];
      keep = hn::And(keep, hn::Eq(hn::Load(di, marks), hn::Zero(di)));
    }
    steep = hn::CountTrue(di, hn::AndNot(keep, valid));
    valid = hn::And(valid, keep);
  }
  // Range-dependent variance: (k * range)^2 grows with range squared, as stereo depth error does with depth.
  const auto dx = hn::Sub(qx, hn::Set(df, p.sensor[0])), dy = hn::Sub(qy, hn::Set(df, p.sensor[1])),
             dz = hn::Sub(qz, hn::Set(df, p.sensor[2]));
  const auto var = hn::MulAdd(hn::Set(df, p.k2), hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dz, dz))), hn::Set(df, p.var0));
  auto band = hn::Zero(di);
  for (int k = 1; k < p.bands; ++k)
    band = hn::Add(band, hn::IfThenElseZero(hn::Gt(cell, hn::Set(di, p.band_start[k] - 1)), hn::Set(di, 1)));
  for (int b = 0; b < p.bands; ++b) {
    const auto m = p.bands == 1 ? valid : hn::And(valid, hn::Eq(band, hn::Set(di, b)));
    BandBucket& out = buckets[b];
    // Compressed in registers and stored as whole vectors (the buckets have room for one more). With
    // AVX-512, CompressStore is a compress to memory, which is slow on Intel's cores: the bucketing pass of
    // stm_terrain_benchmark took 0.64 ms with it, 0.60 with this (2-core Xeon VM).
    hn::Vec<decltype(di)> lanes[3] = {cell, hn::BitCast(di, qz), hn::BitCast(di, var)};
    CompressLanesOf(di, m, lanes);
    hn::StoreU(lanes[0], di, out.cell + out.count);
    hn::StoreU(hn::BitCast(df, lanes[1]), df, out.z + out.count);
    hn::StoreU(hn::BitCast(df, lanes[2]), df, out.var + out.count);
    out.count += hn::CountTrue(di, m);
  }
  return steep;
}

template <Layout L>
size_t BucketRange(const uint8_t* xyz, const uint8_t* normals, const uint8_t* drop, size_t drop_step, size_t i0,
                   size_t i1, size_t step, const PointTransform& p, BandBucket* buckets, size_t* done) {
  const hn::ScalableTag<float> df;
  const size_t n = hn::Lanes(df);
  size_t steep = 0, i = i0;
  for (; i + n <= i1; i += n)
    steep += BucketBlock<L>(xyz + i * step, normals ? normals + i * step : nullptr, drop ? drop + i * drop_step : nullptr,
                            drop_step, step, p, buckets);
  *done = i;
  return steep;
}

size_t BucketPoints(const uint8_t* xyz, const uint8_t* normals, const uint8_t* drop, size_t drop_step, size_t i0,
                    size_t i1, size_t step, const PointTransform& p, BandBucket* buckets) {
  size_t steep = 0, i = i0;
  if (!normals && step == 12) {
    steep = BucketRange<Layout::kXyz12>(xyz, nullptr, drop, drop_step, i0, i1, step, p, buckets, &i);
  } else if (!normals && step == 16) {
    steep = BucketRange<Layout::kXyz16>(xyz, nullptr, drop, drop_step, i0, i1, step, p, buckets, &i);
  } else if (HWY_TARGET != HWY_SCALAR && normals == xyz + 12 && step == 24) {
    steep = BucketRange<Layout::kXyzNormal24>(xyz, normals, drop, drop_step, i0, i1, step, p, buckets, &i);
  } else {
    steep = BucketRange<Layout::kGather>(xyz, normals, drop, drop_step, i0, i1, step, p, buckets, &i);
  }
  if (i < i1) {
    // The last partial vector, from a padded copy: NaN points fill the lanes past the cloud's end.
    constexpr size_t kMax = HWY_MAX_BYTES / sizeof(float);
    float tail_xyz[3 * kMax], tail_normals[3 * kMax];
    uint8_t tail_drop[kMax];
    std::fill(tail_xyz, tail_xyz + 3 * kMax, std::numeric_limits<float>::quiet_NaN());
    std::fill(tail_normals, tail_normals + 3 * kMax, 0.0f);
    std::fill(tail_drop, tail_drop + kMax, 0);
    for (size_t k = 0; k < kMax && i + k < i1; ++k) {  // i1 - i < a vector: the bound only tells the compiler
      std::memcpy(tail_xyz + 3 * k, xyz + (i + k) * step, 3 * sizeof(float));
      if (normals) std::memcpy(tail_normals + 3 * k, normals + (i + k) * step, 3 * sizeof(float));
      if (drop) tail_drop[k] = drop[(i + k) * drop_step];
    }
    steep += BucketBlock<Layout::kGather>(reinterpret_cast<const uint8_t*>(tail_xyz),
                                          normals ? reinterpret_cast<const uint8_t*>(tail_normals) : nullptr,
                                          drop ? tail_drop : nullptr, 1, 3 * sizeof(float), p, buckets);
  }
  return steep;
}

}  // namespace HWY_NAMESPACE
}  // namespace terrain_kernels
}  // namespace stm
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace stm {
namespace terrain_kernels {

HWY_EXPORT(BucketPoints);

size_t bucketPoints(const uint8_t* xyz, const uint8_t* normals, const uint8_t* drop, size_t drop_step, size_t i0,
                    size_t i1, size_t step, const PointTransform& p, BandBucket* buckets) {
  return HWY_DYNAMIC_DISPATCH(BucketPoints)(xyz, normals, drop, drop_step, i0, i1, step, p, buckets);
}

}  // namespace terrain_kernels
}  // namespace stm
#endif
