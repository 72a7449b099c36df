#include "stereo_terrain_mapping/core/fusion/raycaster.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/fast_math.h"
#include "stereo_terrain_mapping/core/common/target_clones.h"
#include "stereo_terrain_mapping/core/fusion/depth_pyramid.h"
#include "src/core/fusion/fusion_kernels.h"

namespace stm {

namespace {

enum class Sample { kNoBrick, kUnobserved, kObserved };

struct Marcher {
  const TsdfVolume& volume;
  float inv_voxel, voxel, trunc, brick_m;

  Sample sample(const Eigen::Vector3f& p, float* f) const {
    const Eigen::Vector3i g(fastFloorBounded(p.x() * inv_voxel), fastFloorBounded(p.y() * inv_voxel),
                            fastFloorBounded(p.z() * inv_voxel));
    const TsdfVolume::Brick* b = volume.brickAt(g);
    if (!b) return Sample::kNoBrick;
    const int i = TsdfVolume::voxelInBrick(g);
    *f = TsdfVolume::decodeTsdf(b->tsdf[i]);
    return TsdfVolume::observed(*f) ? Sample::kObserved : Sample::kUnobserved;
  }

  // The zero crossing near two samples that bracket it: on the line through the trilinear tsdf at the two
  // points (KinFu), or through the samples' own values. The interpolated values need not bracket zero
  // themselves, since each sample is the value of the voxel its point falls in, not the field's at the
  // point. Requiring that they did (as this did before) sent a third of the crossings to the samples'
  // values, up to half a voxel off, and that error pattern moved ICP by a millimetre on a frame matched
  // against itself. The line is taken unless it falls by no more than kMinDrop or meets zero more than a
  // step outside the samples. fusion_kernels::marchRow is the same rule.
  static constexpr float kMinDrop = 1e-3f;
  float refine(const Eigen::Vector3f& o, const Eigen::Vector3f& dir, float t_prev, float f_prev, float t,
               float f) const {
    float fi_prev, fi;
    if (volume.interpolate(o + dir * t_prev, &fi_prev) && volume.interpolate(o + dir * t, &fi) &&
        fi_prev - fi > kMinDrop) {
      const float share = fi_prev / (fi_prev - fi);
      if (share > -1.0f && share < 2.0f) return t_prev + (t - t_prev) * share;
    }
    return t_prev + (t - t_prev) * f_prev / (f_prev - f);
  }

  // First positive-to-negative crossing in [t0, t1] along o + t * dir (dir unit length). Returns a negative
  // value when there is none, or when the ray meets the back of a surface (negative before any positive).
  float march(const Eigen::Vector3f& o, const Eigen::Vector3f& dir, float t0, float t1) const {
    float t = t0, t_prev = -1.0f, f_prev = 0.0f;
    bool have_prev = false;
    while (t <= t1) {
      const Eigen::Vector3f p = o + dir * t;
      float f;
      const Sample s = sample(p, &f);
      if (s == Sample::kNoBrick) {
        have_prev = false;
        t += brick_m;
        continue;
      }
      if (s == Sample::kUnobserved) {
        // Never-observed voxels inside a brick (behind surfaces, outside past frusta). A surface seen from
        // here has a positive band one truncation deep in front of it, so steps of 0.8 truncation cannot
        // jump over it.
        have_prev = false;
        t += 0.8f * trunc;
        continue;
      }
      if (f < 0.0f) {
        if (!have_prev) return -1.0f;  // behind a surface, or entered through its back
        return refine(o, dir, t_prev, f_prev, t, f);
      }
      have_prev = true;
      t_prev = t;
      f_prev = f;
      t += std::max(voxel, f * trunc * 0.8f);
    }
    return -1.0f;
  }
};

// Entry and exit of a ray in an axis-aligned box; false when it misses.
bool clipToBox(const Eigen::Vector3f& o, const Eigen::Vector3f& dir, const Eigen::Vector3f& lo,
               const Eigen::Vector3f& hi, float* t0, float* t1) {
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(dir[a]) < 1e-9f) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    float ta = (lo[a] - o[a]) / dir[a], tb = (hi[a] - o[a]) / dir[a];
    if (ta > tb) std::swap(ta, tb);
    *t0 = std::max(*t0, ta);
    *t1 = std::min(*t1, tb);
  }
  return *t0 <= *t1;
}

struct RayRows {
  const Marcher& m;
  const fusion_kernels::RayMarch* vector_march;  // null: the scalar march for the hinted search as well
  Eigen::Matrix3f R;  // world <- camera
  Eigen::Vector3f o, lo, hi;
  float ifx, ify, cx, cy, min_z, max_z;
  // The hinted search: from 2 truncations before the hint to 3 after (m along the ray). Starting nearer
  // (1-1.5) lost track on the demo's plateau.
  float window_before, window_after;
  bool skip_unhinted;
};

struct RayCounts {
  int hits = 0, hinted = 0, full = 0;
};

// A row's hints and crossings.
struct RowScratch {
  explicit RowScratch(int width) : hint(width), t(width) {}
  std::vector<float> hint, t;
};

// One image row of rays: each searched around its hint (its own measured depth, or the row's last one
// within 8 pixels), by fusion_kernels::marchRow a vector of rays at a time (or the scalar march where the
// volume offers no vector view); then, without skip_unhinted, a full march for the rays that found none.
// Compiled for AVX2 + FMA as well as the baseline and picked at load time (target_clones), for the scalar
// marches' dependency chains.
STM_CLONES_X86_64_V3 void castRow(const RayRows& rr, int v, int width, const float* hint, cv::Vec3f* out,
                                  RowScratch* s, RayCounts* counts) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Marcher& m = rr.m;
  const float ry = (v - rr.cy) * rr.ify;
  float last_hint = 0.0f;  // the row's last measured depth stands in for small holes
  int last_hint_u = -1000;
  for (int u = 0; u < width; ++u) {
    float h = 0.0f;
    if (hint && hint[u] > 0.0f) {
      h = last_hint = hint[u];
      last_hint_u = u;
    } else if (u - last_hint_u <= 8) {
      h = last_hint;
    }
    s->hint[u] = h;
  }
  auto direction = [&](int u, float* len) {
    const Eigen::Vector3f ray_c((u - rr.cx) * rr.ifx, ry, 1.0f);
    *len = ray_c.norm();
    return Eigen::Vector3f(rr.R * ray_c * (1.0f / *len));
  };
  if (rr.vector_march) {
    fusion_kernels::RayRow row;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) row.R[3 * r + c] = rr.R(r, c);
    row.ifx = rr.ifx;
    row.cx = rr.cx;
    row.ry = ry;
    row.min_z = rr.min_z;
    row.max_z = rr.max_z;
    const int found = fusion_kernels::marchRow(*rr.vector_march, row, s->hint.data(), width, s->t.data(), out[0].val);
    counts->hinted += found;
    counts->hits += found;
  } else {
    for (int u = 0; u < width; ++u) {
      out[u] = cv::Vec3f(nan, nan, nan);
      s->t[u] = -1.0f;
      if (!(s->hint[u] > 0.0f)) continue;
      float len;
      const Eigen::Vector3f dir = direction(u, &len);
      const float th = s->hint[u] * len;
      const float t = m.march(rr.o, dir, std::max(rr.min_z * len, th - rr.window_before),
                              std::min(rr.max_z * len, th + rr.window_after));
      if (t < 0.0f) continue;
      s->t[u] = t;
      const Eigen::Vector3f p = rr.o + dir * t;
      out[u] = cv::Vec3f(p.x(), p.y(), p.z());
      ++counts->hinted;
      ++counts->hits;
    }
  }
  // With skip_unhinted, a ray is only searched around its hint: a full march costs the whole range,
  // mostly to find nothing (beyond the depth limit, sky, a wall's shadow), and ICP can only pair the
  // model with where the next frame measures, close to where this one did.
  if (rr.skip_unhinted) return;
  for (int u = 0; u < width; ++u) {
    if (s->t[u] > 0.0f) continue;
    float len;
    const Eigen::Vector3f dir = direction(u, &len);
    // The window bounds a full march; a hinted one is short, and samples outside the window find no
    // brick anyway.
    float t0 = rr.min_z * len, t1 = rr.max_z * len;
    if (!clipToBox(rr.o, dir, rr.lo, rr.hi, &t0, &t1)) continue;
    ++counts->full;
    const float t = m.march(rr.o, dir, t0, t1);
    if (t < 0.0f) continue;
    const Eigen::Vector3f p = rr.o + dir * t;
    out[u] = cv::Vec3f(p.x(), p.y(), p.z());
    ++counts->hits;
  }
}

}  // namespace

RaycastStats raycastVolume(const TsdfVolume& volume, const PinholeCamera& camera,
                           const Eigen::Isometry3d& T_world_camera, const cv::Mat& depth_hint_m,
                           double min_depth_m, double max_depth_m, cv::Mat* vertices_world, cv::Mat* normals_world,
                           bool skip_unhinted) {
  vertices_world->create(camera.height, camera.width, CV_32FC3);
  const bool use_hint = !depth_hint_m.empty() && depth_hint_m.rows == camera.height && depth_hint_m.cols == camera.width;
  const Marcher m{volume, static_cast<float>(1.0 / volume.voxelSizeM()), static_cast<float>(volume.voxelSizeM()),
                  static_cast<float>(volume.truncationM()),
                  static_cast<float>(volume.voxelSizeM() * TsdfVolume::kBrickSide)};
  const Eigen::Matrix3f R = T_world_camera.linear().cast<float>();
  const Eigen::Vector3f o = T_world_camera.translation().cast<float>();
  const Eigen::Vector3f lo = (volume.origin().cast<double>() * volume.voxelSizeM()).cast<float>();
  const Eigen::Vector3f hi = lo + Eigen::Vector3f::Constant(static_cast<float>(volume.sizeM()));
  // Single-precision reciprocals: a double division per pixel cost more than the hinted march itself.
  const float ifx = static_cast<float>(1.0 / camera.fx), ify = static_cast<float>(1.0 / camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  const float min_z = static_cast<float>(min_depth_m), max_z = static_cast<float>(max_depth_m);
  fusion_kernels::RayMarch vm;
  vm.tsdf_base = volume.tsdfBase();
  vm.inv_scale = 1.0f / TsdfVolume::kTsdfScale;
  vm.brick_offset = volume.brickOffsets();
  vm.no_brick = TsdfVolume::kNoBrickOffset;
  for (int a = 0; a < 3; ++a) {
    vm.origin[a] = volume.origin()[a];
    vm.o[a] = o[a];
  }
  vm.mask = volume.resolution() - 1;
  vm.bricks_per_side = volume.bricksPerSide();
  vm.inv_voxel = m.inv_voxel;
  vm.voxel = m.voxel;
  vm.trunc = m.trunc;
  vm.brick_m = m.brick_m;
  vm.window_before = 2.0f * m.trunc;
  vm.window_after = 3.0f * m.trunc;
  const RayRows rays{m, vm.brick_offset ? &vm : nullptr, R, o, lo, hi, ifx, ify, cx, cy, min_z, max_z,
                     vm.window_before, vm.window_after, skip_unhinted};
  std::atomic<int> hits{0}, hinted{0}, full{0};
  cv::parallel_for_(cv::Range(0, camera.height), [&](const cv::Range& band) {
    RayCounts counts;
    RowScratch scratch(camera.width);
    for (int v = band.start; v < band.end; ++v)
      castRow(rays, v, camera.width, use_hint ? depth_hint_m.ptr<float>(v) : nullptr,
              vertices_world->ptr<cv::Vec3f>(v), &scratch, &counts);
    hits += counts.hits;
    hinted += counts.hinted;
    full += counts.full;
  });
  computeNormalMap(*vertices_world, o, 0.1f, normals_world);
  return RaycastStats{hits.load(), hinted.load(), full.load()};
}

}  // namespace stm
