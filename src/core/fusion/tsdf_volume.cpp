#include "stereo_terrain_mapping/core/fusion/tsdf_volume.h"

#include "src/core/fusion/fusion_kernels.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/fast_math.h"

namespace stm {

TsdfVolume::TsdfVolume(int resolution, double size_m, double truncation_m, int max_weight)
    : n_(resolution),
      nb_(resolution / kBrickSide),
      mask_(resolution - 1),
      voxel_m_(size_m / resolution),
      truncation_m_(truncation_m),
      max_weight_(clampedMaxWeight(max_weight)) {
  if (resolution < kBrickSide || (resolution & (resolution - 1)) != 0)
    throw std::invalid_argument("TsdfVolume: resolution must be a power of two >= 8");
  if (!(size_m > 0.0) || !(truncation_m > 0.0)) throw std::invalid_argument("TsdfVolume: sizes must be > 0");
  table_.assign(static_cast<size_t>(nb_) * nb_ * nb_, nullptr);
  brick_offset_.assign(table_.size(), kNoBrickOffset);
  touched_.assign(table_.size(), 0);
}

Eigen::Vector3i TsdfVolume::originCentredAt(const Eigen::Vector3d& p_world) const {
  Eigen::Vector3i o;
  for (int a = 0; a < 3; ++a) o[a] = fastFloor(p_world[a] / voxel_m_ + 0.5) - n_ / 2;
  return o;
}

void TsdfVolume::reset(const Eigen::Vector3i& origin) {
  std::fill(table_.begin(), table_.end(), nullptr);
  std::fill(brick_offset_.begin(), brick_offset_.end(), kNoBrickOffset);
  free_bricks_.clear();
  for (auto& chunk : chunks_)
    for (int i = (1 << kChunkBits) - 1; i >= 0; --i) free_bricks_.push_back(&chunk[i]);
  allocated_ = 0;
  origin_ = origin;
}

void TsdfVolume::addChunk() {
  constexpr size_t kChunk = size_t{1} << kChunkBits;
  if (chunks_.empty()) {  // the first chunk: reserve the region
    // Every brick the table can hold, within the offsets' reach (bytes in 31 bits), in whole chunks.
    const size_t reach = ((size_t{1} << 31) - (size_t{1} << 20)) / sizeof(Brick) / kChunk * kChunk;
    region_bricks_ = std::min(reach, (table_.size() + kChunk - 1) / kChunk * kChunk);
    // Default-initialised: the pages stay untouched until a chunk is taken.
    region_.reset(new (std::nothrow) Brick[region_bricks_]);
    if (!region_) region_bricks_ = 0;
  }
  Brick* chunk = nullptr;
  if (region_used_ + kChunk <= region_bricks_) {
    chunk = region_.get() + region_used_;
    region_used_ += kChunk;
  } else {
    own_chunks_.emplace_back(new Brick[kChunk]);
    chunk = own_chunks_.back().get();
  }
  chunks_.push_back(chunk);
  for (int i = static_cast<int>(kChunk) - 1; i >= 0; --i) {
    Brick& b = chunk[i];
    // Written now, so that the pages are mapped before a frame needs them (allocateBrick writes them again).
    std::fill(std::begin(b.tsdf), std::end(b.tsdf), kUnobservedCode);
    std::fill(std::begin(b.weight), std::end(b.weight), uint8_t{0});
    free_bricks_.push_back(&b);
  }
}

void TsdfVolume::reserveBricks(int bricks) {
  while (static_cast<int>(free_bricks_.size()) < bricks) addChunk();
}

TsdfVolume::Brick* TsdfVolume::allocateBrick() {
  if (free_bricks_.empty()) addChunk();
  Brick* b = free_bricks_.back();
  free_bricks_.pop_back();
  std::fill(std::begin(b->tsdf), std::end(b->tsdf), kUnobservedCode);
  std::fill(std::begin(b->weight), std::end(b->weight), uint8_t{0});
  ++allocated_;
  return b;
}

void TsdfVolume::setBrick(int table_index, Brick* b) {
  table_[table_index] = b;
  // Addresses as integers: the chunks are separate allocations, so pointer subtraction would be undefined.
  const intptr_t voxels = (reinterpret_cast<intptr_t>(b->tsdf) - reinterpret_cast<intptr_t>(chunks_.front()[0].tsdf)) /
                          static_cast<intptr_t>(sizeof(b->tsdf[0]));
  // Leave room for the voxel index added to the offset, and for the reader's byte offsets (twice it).
  if (voxels <= INT32_MIN / 2 + kBrickVoxels || voxels >= INT32_MAX / 2 - kBrickVoxels) offsets_usable_ = false;
  brick_offset_[table_index] = static_cast<int32_t>(voxels);
}

void TsdfVolume::freeBrick(int table_index) {
  free_bricks_.push_back(table_[table_index]);
  table_[table_index] = nullptr;
  brick_offset_[table_index] = kNoBrickOffset;
  --allocated_;
}

bool TsdfVolume::voxel(const Eigen::Vector3i& g, float* tsdf, int* weight) const {
  const Brick* b = brickAt(g);
  if (!b) return false;
  const int i = voxelInBrick(g);
  if (b->weight[i] == 0) return false;
  *tsdf = decodeTsdf(b->tsdf[i]);
  *weight = b->weight[i];
  return true;
}

bool TsdfVolume::interpolate(const Eigen::Vector3f& p_world, float* tsdf) const {
  const float inv = static_cast<float>(1.0 / voxel_m_);
  const Eigen::Vector3f q = p_world * inv - Eigen::Vector3f::Constant(0.5f);
  const Eigen::Vector3i g0(fastFloor(q.x()), fastFloor(q.y()), fastFloor(q.z()));
  const Eigen::Vector3f f = q - g0.cast<float>();
  float values[8];
  constexpr int kLast = kBrickSide - 1;
  if ((g0.x() & kLast) < kLast && (g0.y() & kLast) < kLast && (g0.z() & kLast) < kLast) {
    // All eight neighbours in one brick (two cases in three): one table lookup.
    const Brick* b = brickAt(g0);
    if (!b) return false;
    const int i0 = voxelInBrick(g0);
    static constexpr int kOffsets[8] = {0, 1, kBrickSide, kBrickSide + 1, kBrickSide * kBrickSide,
                                        kBrickSide * kBrickSide + 1, kBrickSide * kBrickSide + kBrickSide,
                                        kBrickSide * kBrickSide + kBrickSide + 1};
    for (int c = 0; c < 8; ++c) {
      values[c] = decodeTsdf(b->tsdf[i0 + kOffsets[c]]);
      if (!observed(values[c])) return false;
    }
  } else {
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3i g = g0 + Eigen::Vector3i(c & 1, (c >> 1) & 1, (c >> 2) & 1);
      const Brick* b = brickAt(g);
      if (!b) return false;
      values[c] = decodeTsdf(b->tsdf[voxelInBrick(g)]);
      if (!observed(values[c])) return false;
    }
  }
  const float x00 = values[0] + (values[1] - values[0]) * f.x();
  const float x10 = values[2] + (values[3] - values[2]) * f.x();
  const float x01 = values[4] + (values[5] - values[4]) * f.x();
  const float x11 = values[6] + (values[7] - values[6]) * f.x();
  const float y0 = x00 + (x10 - x00) * f.y();
  const float y1 = x01 + (x11 - x01) * f.y();
  *tsdf = y0 + (y1 - y0) * f.z();
  return true;
}

int TsdfVolume::integrate(const cv::Mat& depth_m, const PinholeCamera& camera,
                          const Eigen::Isometry3d& T_world_camera, double behind_k) {
  CV_Assert(depth_m.type() == CV_32FC1);
  // fusion_kernels::updateBrick computes pixel indices in floats, exact up to 2^24.
  if (static_cast<uint64_t>(depth_m.rows) * (depth_m.step / sizeof(float)) > (uint64_t{1} << 24))
    throw std::invalid_argument("TsdfVolume::integrate: depth image over 2^24 pixels");
  ++frame_stamp_;
  work_list_.clear();
  const Eigen::Matrix3f R_wc = T_world_camera.linear().cast<float>();
  const Eigen::Vector3f C_w = T_world_camera.translation().cast<float>();
  const float inv_voxel = static_cast<float>(1.0 / voxel_m_);
  const float trunc = static_cast<float>(truncation_m_);
  const float brick_m = static_cast<float>(kBrickSide * voxel_m_);

  // 1. Bricks along each measurement's truncation band (fusion_kernels::claimBricksRow). Every second
  // pixel and row: at 3.5 m a pixel step of two is about 1 cm, far below a brick's 4.7 cm. Rows are split
  // over threads; a brick is claimed once by whichever thread swaps this frame's stamp in first, and only
  // new bricks are allocated serially.
  const int stripes = std::max(1, cv::getNumThreads()) * 4;
  std::vector<std::vector<int>> claimed(stripes);
  fusion_kernels::BrickClaim claim;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) claim.R[3 * r + c] = R_wc(r, c);
    claim.C[r] = C_w[r];
    claim.origin[r] = origin_[r];
  }
  claim.ifx = static_cast<float>(1.0 / camera.fx);
  claim.ify = static_cast<float>(1.0 / camera.fy);
  claim.cx = static_cast<float>(camera.cx);
  claim.cy = static_cast<float>(camera.cy);
  claim.inv_voxel = inv_voxel;
  claim.trunc = trunc;
  claim.behind_k = static_cast<float>(behind_k);
  claim.half_brick_m = 0.5f * brick_m;
  claim.n = n_;
  claim.mask = mask_;
  claim.nb = nb_;
  claim.touched = touched_.data();
  claim.stamp = frame_stamp_;
  claim.pixel_step = 2;
  cv::parallel_for_(cv::Range(0, stripes), [&](const cv::Range& range) {
    for (int stripe = range.start; stripe < range.end; ++stripe) {
      const int v0 = (depth_m.rows * stripe / stripes) & ~1, v1 = depth_m.rows * (stripe + 1) / stripes;
      for (int v = v0; v < v1; v += 2)
        fusion_kernels::claimBricksRow(claim, depth_m.ptr<float>(v), v, depth_m.cols, &claimed[stripe]);
    }
  });
  for (const std::vector<int>& list : claimed)
    for (int ti : list) {
      if (!table_[ti]) setBrick(ti, allocateBrick());
      work_list_.push_back(ti);
    }

  // 2. Every voxel of those bricks: projective distance along the ray (KinFu: measured depth scaled by the
  // ray's length minus the voxel's distance), truncated, running weighted average.
  const Eigen::Isometry3f T_cw = T_world_camera.inverse().cast<float>();
  const Eigen::Matrix3f R_cw = T_cw.linear();
  const Eigen::Vector3f t_cw = T_cw.translation();
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const int cols = depth_m.cols, rows = depth_m.rows;
  // The voxel loop is fusion_kernels::updateBrick (a brick row a vector).
  fusion_kernels::BrickUpdate update;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) update.R[3 * r + c] = R_cw(r, c);
    update.t[r] = t_cw[r];
  }
  update.fx = fx;
  update.fy = fy;
  update.cx = claim.cx;
  update.cy = claim.cy;
  update.depth = depth_m.ptr<float>(0);
  update.cols = cols;
  update.rows = rows;
  update.stride = static_cast<int>(depth_m.step / sizeof(float));
  update.trunc = trunc;
  update.inv_trunc = 1.0f / trunc;
  update.max_weight = static_cast<float>(max_weight_);
  update.scale = kTsdfScale;
  update.behind_k = static_cast<float>(behind_k);
  cv::parallel_for_(cv::Range(0, static_cast<int>(work_list_.size())), [&](const cv::Range& range) {
    for (int w = range.start; w < range.end; ++w) {
      const int ti = work_list_[w];
      Brick& b = *table_[ti];
      if (w + 2 < range.end) {
        const Brick* next = table_[work_list_[w + 2]];
        const char* bytes = reinterpret_cast<const char*>(next);
        for (size_t line = 0; line < sizeof(Brick); line += 64) __builtin_prefetch(bytes + line, 1);
      }
      const int bx = ti % nb_, by = (ti / nb_) % nb_, bz = ti / (nb_ * nb_);
      float wx[kBrickSide], wy[kBrickSide], wz[kBrickSide];
      for (int i = 0; i < kBrickSide; ++i) {
        wx[i] = (globalFromStorage(bx * kBrickSide + i, 0) + 0.5f) * static_cast<float>(voxel_m_);
        wy[i] = (globalFromStorage(by * kBrickSide + i, 1) + 0.5f) * static_cast<float>(voxel_m_);
        wz[i] = (globalFromStorage(bz * kBrickSide + i, 2) + 0.5f) * static_cast<float>(voxel_m_);
      }
      fusion_kernels::updateBrick(update, wx, wy, wz, b.tsdf, b.weight);
    }
  });
  return static_cast<int>(work_list_.size());
}

bool TsdfVolume::visitIfSurface(const Brick& b, int idx, const int storage[3], int min_weight,
                                const SurfaceVisitor& visit) const {
  // Within one voxel of the zero crossing, observed at least min_weight (and at least once) times.
  const int w = b.weight[idx];
  const float tsdf = decodeTsdf(b.tsdf[idx]);
  if (w == 0 || w < min_weight || std::fabs(tsdf) * truncation_m_ >= voxel_m_) return false;
  const Eigen::Vector3i g(globalFromStorage(storage[0], 0), globalFromStorage(storage[1], 1),
                          globalFromStorage(storage[2], 2));
  visit((g.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * static_cast<float>(voxel_m_), tsdf, w);
  return true;
}

void TsdfVolume::visitBrickSurface(int table_index, int min_weight, const SurfaceVisitor& visit) const {
  const Brick& b = *table_[table_index];
  const int bx = table_index % nb_, by = (table_index / nb_) % nb_, bz = table_index / (nb_ * nb_);
  int idx = 0;
  for (int k = 0; k < kBrickSide; ++k)
    for (int j = 0; j < kBrickSide; ++j)
      for (int i = 0; i < kBrickSide; ++i, ++idx) {
        const int p[3] = {bx * kBrickSide + i, by * kBrickSide + j, bz * kBrickSide + k};
        visitIfSurface(b, idx, p, min_weight, visit);
      }
}

void TsdfVolume::forEachSurfaceVoxel(int min_weight, const SurfaceVisitor& visit) const {
  for (int ti = 0; ti < static_cast<int>(table_.size()); ++ti)
    if (table_[ti]) visitBrickSurface(ti, min_weight, visit);
}

void TsdfVolume::shiftTo(const Eigen::Vector3i& new_origin, int min_weight, const SurfaceVisitor& on_leaving) {
  // leaving[axis][p]: storage index p on that axis holds a voxel outside the new window.
  std::vector<uint8_t> leaving[3];
  bool any = false;
  for (int a = 0; a < 3; ++a) {
    leaving[a].assign(n_, 0);
    for (int p = 0; p < n_; ++p) {
      const int g = globalFromStorage(p, a);
      leaving[a][p] = (g < new_origin[a] || g >= new_origin[a] + n_);
      any = any || leaving[a][p];
    }
  }
  if (any) {
    for (int ti = 0; ti < static_cast<int>(table_.size()); ++ti) {
      if (!table_[ti]) continue;
      const int b_idx[3] = {ti % nb_, (ti / nb_) % nb_, ti / (nb_ * nb_)};
      bool touches = false;
      for (int a = 0; a < 3 && !touches; ++a)
        for (int i = 0; i < kBrickSide && !touches; ++i) touches = leaving[a][b_idx[a] * kBrickSide + i];
      if (!touches) continue;
      Brick& b = *table_[ti];
      bool observed_left = false;
      int idx = 0;
      for (int k = 0; k < kBrickSide; ++k)
        for (int j = 0; j < kBrickSide; ++j)
          for (int i = 0; i < kBrickSide; ++i, ++idx) {
            const int p[3] = {b_idx[0] * kBrickSide + i, b_idx[1] * kBrickSide + j, b_idx[2] * kBrickSide + k};
            if (!(leaving[0][p[0]] || leaving[1][p[1]] || leaving[2][p[2]])) {
              observed_left = observed_left || b.weight[idx] > 0;
              continue;
            }
            if (on_leaving) visitIfSurface(b, idx, p, min_weight, on_leaving);
            b.tsdf[idx] = kUnobservedCode;
            b.weight[idx] = 0;
          }
      if (!observed_left) freeBrick(ti);
    }
  }
  origin_ = new_origin;
}

}  // namespace stm
