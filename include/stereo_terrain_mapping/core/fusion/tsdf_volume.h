// The truncated signed distance volume of KinectFusion Large Scale, for the CPU.
//
// Why not a dense array as on the GPU: a 512^3 sweep per frame was measured at about 340 ms on this
// machine's two cores, ten times the frame budget. The volume is therefore a dense table of 8^3-voxel
// bricks, allocated only where a measurement's truncation band passes (as in voxel hashing), and
// integration touches only the bricks the current frame reaches.
//
// Why a cyclic buffer: the volume follows the camera (KinFu LS). Voxel g (a global integer index, world
// point (g + 0.5) * voxel_size) lives at storage index g mod N whatever the window's origin, so moving the
// window only clears the slab that leaves; nothing that stays is copied.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"

namespace stm {

class TsdfVolume {
 public:
  static constexpr int kBrickSide = 8;
  static constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;

  // The tsdf is stored in 16-bit fixed point, kTsdfScale a unit (KinFu's short tsdf; a step is 1.8 um at
  // a 3 cm truncation): a brick takes 1.5 KB instead of 2.5 with floats, and integration streams every
  // brick the frame reaches (6300 a 7-Scenes frame) through the cache. On the 2-core Xeon VM that did not
  // change the integration's time by itself (its limits there are the depth gather and the divider); it is
  // for memory and for machines with less cache.
  static constexpr float kTsdfScale = 16384.0f;
  // A never-observed voxel holds this code (decoded 1.99994, outside [-1, 1]) besides weight 0, so that
  // the ray caster, which reads nothing else, touches one array: each sample is one cache line, not two.
  static constexpr int16_t kUnobservedCode = INT16_MAX;
  static constexpr float kUnobserved = kUnobservedCode / kTsdfScale;
  static float decodeTsdf(int16_t code) { return static_cast<float>(code) * (1.0f / kTsdfScale); }
  static bool observed(float tsdf) { return tsdf <= 1.0f; }

  struct Brick {
    int16_t tsdf[kBrickVoxels];    // truncated distance / truncation in [-1, 1], times kTsdfScale;
                                   // kUnobservedCode if never seen
    uint8_t weight[kBrickVoxels];  // 0 = never observed
  };

  // resolution: voxels per side, a power of two and a multiple of kBrickSide.
  TsdfVolume(int resolution, double size_m, double truncation_m, int max_weight);

  int resolution() const { return n_; }
  double sizeM() const { return n_ * voxel_m_; }
  double voxelSizeM() const { return voxel_m_; }
  double truncationM() const { return truncation_m_; }
  int maxWeight() const { return max_weight_; }
  // The weight cap a volume built with max_weight holds (weights are 8-bit).
  static int clampedMaxWeight(int max_weight) { return max_weight < 1 ? 1 : (max_weight > 255 ? 255 : max_weight); }

  // Global voxel index of the window's minimum corner. The window covers [origin, origin + N) per axis.
  const Eigen::Vector3i& origin() const { return origin_; }
  Eigen::Vector3d centre() const { return (origin_.cast<double>() + Eigen::Vector3d::Constant(0.5 * n_)) * voxel_m_; }
  // The origin that puts the window's centre at (the voxel nearest to) a world point.
  Eigen::Vector3i originCentredAt(const Eigen::Vector3d& p_world) const;

  // Clears everything and places the window.
  void reset(const Eigen::Vector3i& origin);

  // Fuses one depth map (CV_32FC1 metres, 0 = missing). Returns the number of bricks updated. A measurement
  // updates the voxels in front of it and up to max(truncation, behind_k d^2) behind it (d its depth, the
  // stored value clamped at -1): with behind_k = 0 one truncation (KinFu). Noisy depth needs the wider band:
  // a measurement more than a truncation short of the surface would otherwise leave the voxels at the
  // surface unchanged while every long one updates them, a bias away from the camera.
  int integrate(const cv::Mat& depth_m, const PinholeCamera& camera, const Eigen::Isometry3d& T_world_camera,
                double behind_k = 0.0);

  // Moves the window. Every observed surface voxel (|tsdf| within one voxel of zero, weight >= min_weight)
  // of the slab that leaves is handed to on_leaving, then the slab is cleared; bricks left empty return
  // to the pool.
  using SurfaceVisitor = std::function<void(const Eigen::Vector3f& p_world, float tsdf, int weight)>;
  void shiftTo(const Eigen::Vector3i& new_origin, int min_weight, const SurfaceVisitor& on_leaving);

  // Visits every observed surface voxel of the window.
  void forEachSurfaceVoxel(int min_weight, const SurfaceVisitor& visit) const;

  // Voxel by global index; false outside the window or where never observed.
  bool voxel(const Eigen::Vector3i& g, float* tsdf, int* weight) const;
  // Trilinear interpolation at a world point; false unless all eight neighbours were observed.
  bool interpolate(const Eigen::Vector3f& p_world, float* tsdf) const;
  // The brick holding global voxel g, or nullptr (outside the window, or nothing allocated there). Inline:
  // the ray caster calls it for every sample.
  const Brick* brickAt(const Eigen::Vector3i& g) const {
    return inWindow(g) ? table_[tableIndex(g)] : nullptr;
  }
  static int voxelInBrick(const Eigen::Vector3i& g) {
    return (g.x() & (kBrickSide - 1)) + kBrickSide * ((g.y() & (kBrickSide - 1)) + kBrickSide * (g.z() & (kBrickSide - 1)));
  }
  bool inWindow(const Eigen::Vector3i& g) const {
    // One unsigned compare per axis covers both bounds.
    return static_cast<unsigned>(g.x() - origin_.x()) < static_cast<unsigned>(n_) &&
           static_cast<unsigned>(g.y() - origin_.y()) < static_cast<unsigned>(n_) &&
           static_cast<unsigned>(g.z() - origin_.z()) < static_cast<unsigned>(n_);
  }

  size_t allocatedBricks() const { return allocated_; }
  // Allocates (and touches) chunks until at least `bricks` bricks are free, so that the first frames do not
  // pay for fresh memory (see KinfuLargeScale's constructor).
  void reserveBricks(int bricks);
  // Bytes held: the brick chunks (never returned: a shift frees bricks into the pool it allocates from, so
  // this is the peak of the window's bricks) and the tables, fixed by the volume's size.
  size_t memoryBytes() const {
    return chunks_.size() * (sizeof(Brick) << kChunkBits) + table_.size() * sizeof(Brick*) +
           brick_offset_.size() * sizeof(int32_t) + touched_.size() * sizeof(uint32_t);
  }

  // For vector readers (the ray caster): each table entry's brick as the offset, in voxels (int16_t), of
  // its tsdf from one base (kNoBrickOffset where none), twice which fits 32 bits, so that a vector of
  // voxels is two 32-bit gathers (the second at byte offsets), not a gather of 64-bit pointers and a load
  // per lane. Entry ((bz * nb + by) * nb + bx) holds storage block
  // (bx, by, bz) = (g mod N) / kBrickSide. Null when nothing
  // was ever allocated, or when a chunk lies beyond 32-bit reach of the first (readers then go scalar).
  static constexpr int32_t kNoBrickOffset = INT32_MIN;
  const int16_t* tsdfBase() const { return offsets_usable_ && !chunks_.empty() ? chunks_.front()[0].tsdf : nullptr; }
  const int32_t* brickOffsets() const { return tsdfBase() ? brick_offset_.data() : nullptr; }
  int bricksPerSide() const { return nb_; }

 private:
  int tableIndex(const Eigen::Vector3i& g) const {
    return (((g.z() & mask_) >> 3) * nb_ + ((g.y() & mask_) >> 3)) * nb_ + ((g.x() & mask_) >> 3);
  }
  Brick* allocateBrick();
  void addChunk();  // 1 << kChunkBits bricks more, never observed, in the free list
  void setBrick(int table_index, Brick* b);  // keeps brick_offset_ in step with table_
  void freeBrick(int table_index);
  // Global index of the voxel stored at storage index p (0 <= p < N) for the current origin.
  int globalFromStorage(int p, int axis) const { return origin_[axis] + ((p - origin_[axis]) & mask_); }
  void visitBrickSurface(int table_index, int min_weight, const SurfaceVisitor& visit) const;
  // The one test of a surface voxel (shared by export and shift): visits it if it is one.
  bool visitIfSurface(const Brick& b, int idx, const int storage[3], int min_weight,
                      const SurfaceVisitor& visit) const;

  static constexpr int kChunkBits = 10;  // bricks come in chunks of 1024 (1.5 MB) so pointers stay valid
  int n_, nb_, mask_;
  double voxel_m_, truncation_m_;
  int max_weight_;
  Eigen::Vector3i origin_ = Eigen::Vector3i::Zero();
  std::vector<Brick*> table_;          // brick per storage block, nullptr = none
  std::vector<int32_t> brick_offset_;  // the same as offsets from tsdfBase(), kNoBrickOffset = none
  bool offsets_usable_ = true;
  std::vector<uint32_t> touched_;      // frame stamp per storage block: collects this frame's bricks once
  uint32_t frame_stamp_ = 0;
  // Chunks are cut from one reservation of address space for the window's bricks (at most 2 GB, touched
  // only as chunks are taken): the ray caster reads bricks by 32-bit offsets from the first, and separate
  // allocations of a chunk landed terabytes apart (glibc serves a 1.5 MB block from the heap or by mmap,
  // by what was freed before), which sent the ray cast to its scalar fallback for the volume's life
  // (test_euroc_tracking run on its own did). Beyond the reservation, or if it is refused, chunks of their own.
  std::unique_ptr<Brick[]> region_;
  size_t region_bricks_ = 0, region_used_ = 0;  // reserved at the first chunk (0 if refused), taken
  std::vector<std::unique_ptr<Brick[]>> own_chunks_;
  std::vector<Brick*> chunks_;  // each chunk's first brick, the first one's tsdf the offsets' base
  std::vector<Brick*> free_bricks_;
  size_t allocated_ = 0;
  std::vector<int> work_list_;         // table indices touched by the current integration
};

}  // namespace stm
