// The TSDF integration's brick claims and voxel update (a z slice of a brick, whole vectors at a time), the
// ray march, the normals and the pyramid's downsampling (fusion_kernels.cpp), the ICP sums and the model's
// and the frame's packing (icp_kernels.cpp), vectorised with Highway and picked at run time, like the SAD
// matcher's kernels (sad_kernels.h). Private to the fusion's sources.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace stm {
namespace fusion_kernels {

struct BrickUpdate {
  float R[9], t[3];           // camera <- world, row major
  float fx, fy, cx, cy;
  const float* depth;         // metres, row major, `stride` floats a row; NaN or <= 0 where missing
  int cols, rows, stride;
  float trunc, inv_trunc;     // truncation distance, m, and its inverse
  float max_weight;
  float scale;                // TsdfVolume::kTsdfScale: stored codes per unit of tsdf
  // A measurement updates voxels up to max(trunc, behind_k d^2) behind it (d its depth; the value clamped
  // at -1): behind_k = the noise model's k times the sigmas kept (0: trunc alone, KinFu's).
  float behind_k = 0.0f;
};

// TsdfVolume::integrate's first step for one image row: the bricks along each measurement's band, from a
// truncation in front to the band behind (behind_k as BrickUpdate's), sampled no farther apart along the
// ray than half a brick, every `pixel_step`-th pixel. A brick whose touched[] entry is not yet `stamp` is
// claimed (the entry swapped to stamp, atomically: rows run on several threads) and its table index
// appended to *claimed. A vector of pixels at a time: the scalar loop took a third of the integration.
struct BrickClaim {
  float R[9], C[3];             // world <- camera rotation (row major), camera centre in the world
  float ifx, ify, cx, cy;       // the depth image's camera: 1 / fx, 1 / fy, principal point
  float inv_voxel, trunc, behind_k, half_brick_m;
  int32_t origin[3];            // the window's first global voxel index per axis
  int32_t n, mask, nb;          // voxels per side of the window, n - 1 (n a power of two), bricks per side
  uint32_t* touched;            // per table index: the frame stamp of the last claim
  uint32_t stamp;
  int pixel_step;
};
void claimBricksRow(const BrickClaim& c, const float* depth_row, int v, int cols, std::vector<int>* claimed);

// One 8^3 brick: voxel centres wx[i], wy[j], wz[k] (world, m), tsdf and weight in x-fastest order. Each
// voxel that sees a measurement in front of it (or less than the band behind it) takes the projective
// distance into its running weighted average, as TsdfVolume::integrate documents.
// The tsdf in TsdfVolume's fixed point (code = tsdf * scale, rounded).
void updateBrick(const BrickUpdate& p, const float* wx, const float* wy, const float* wz, int16_t* tsdf,
                 uint8_t* weight);

// Projective point-to-plane ICP's sums over a batch of the current frame's points (ProjectiveIcp): each
// point is moved into the world and projected into the model's view, paired with the model's vertex there,
// gated by distance and normal angle, and its Jacobian row j = [(p - c) x n, n] and residual
// r = n . (p - m) summed as the upper triangle of j^T j (21), j^T r (6) and r^2, in that order.
//
// The current points come planar and packed (only the pixels with a vertex and a normal, in plain arrays),
// the model interleaved (a pixel's normal and vertex side by side): gathering the current pixels from
// their x y z images cost a quarter of ICP's time in cache misses on the 2-core EPYC VM, and the model's
// two images two misses a pair where one does.
struct IcpBatch {
  // Camera frame; `count` points, the arrays readable up to a whole vector past it (kIcpBatchPadding),
  // the padding's nx NaN (unused).
  const float *x, *y, *z, *nx, *ny, *nz;
  int count;
  float R_wc[9], t_wc[3]; // world <- current camera, row major
  float R_mw[9], t_mw[3]; // model camera <- world
  float fx, fy, cx, cy;   // the model's camera
  // ModelPyramid::packed: nx ny nz x y z per pixel in 16 bits (nx -32768 where none), model_step 32-bit
  // words a row; a normal is its components times model_normal_unit, a vertex (world) model_centre plus
  // its components times model_unit.
  const int32_t* model;
  int model_cols, model_rows, model_step;
  float model_unit, model_normal_unit, model_centre[3];
  float gate2, cos_gate;  // squared distance gate (m^2), cosine of the angle gate
  float noise_floor2, noise_k2;  // residual variance floor^2 + k^2 z^4 (m^2, 1/m^2); k2 = 0: unweighted
  // Agreement instead of the angle gate (agree_n2 > 0): a pair counts when its point-to-plane residual is
  // within sqrt(agree_n2) sigmas of the depth's noise, sigma^2 = agree_floor2 + agree_k2 z^4, whatever the
  // current pixel's normal (at stereo's noise the frame's own normals are too noisy to gate on).
  float agree_n2 = 0.0f, agree_floor2 = 0.0f, agree_k2 = 0.0f;
};

// Floats of padding an IcpBatch's arrays need past their count: the widest vector Highway may pick.
constexpr int kIcpBatchPadding = 16;

// Adds the batch's sums to sums[28] and the points that found a model surface where they project (before
// the gates) to *overlap; returns the number of pairs.
int accumulateIcpBatch(const IcpBatch& batch, float* sums, int* overlap);

// The ray caster's march through the TSDF (raycaster.cpp), a vector of rays at a time: the scalar march is
// a chain of dependent loads, one sample after another, so rays side by side in lanes overlap their
// memory latency, and the step's case analysis becomes masks instead of mispredicted branches.
struct RayMarch {
  const int16_t* tsdf_base;      // TsdfVolume::tsdfBase()
  float inv_scale;               // 1 / TsdfVolume::kTsdfScale
  const int32_t* brick_offset;   // TsdfVolume::brickOffsets()
  int32_t no_brick;              // TsdfVolume::kNoBrickOffset
  int origin[3];                 // the window's minimum corner, global voxel index
  int mask, bricks_per_side;     // resolution - 1, resolution / 8
  float inv_voxel, voxel, trunc, brick_m;
  float o[3];                    // the rays' common origin, world (m)
  float window_before, window_after;  // the hinted search around the hint's range, m (raycaster.cpp's)
};

// One image row of rays from o: pixel u's ray is R * ((u - cx) * ifx, ry, 1), normalised, searched over
// [max(min_z len, h len - window_before), min(max_z len, h len + window_after)], len the ray's length, for
// its hint h (a depth in m; 0: not searched). The march takes the samples of raycaster.cpp's Marcher::march (a brick's length
// across missing bricks, 0.8 truncation across never-observed voxels, the distance the tsdf allows
// otherwise) up to the first positive-to-negative crossing, refined as Marcher::refine does. Writes each
// ray's crossing t (-1 where none: the window ends first, or the ray meets a surface's back) and its
// point (NaN where none), and returns the number of crossings.
struct RayRow {
  float R[9];  // world <- camera, row major
  float ifx, cx, ry, min_z, max_z;
};
int marchRow(const RayMarch& m, const RayRow& row, const float* hint, int width, float* t, float* xyz);

// One row of a vertex map, as depth_pyramid.cpp's computeVertexMap: ((x - cx) ifx d, ry d, d) per pixel
// where its depth d is positive, NaN otherwise, interleaved. Does pixels 0 to the returned x (exclusive)
// in whole vectors; the caller does the rest. (The scalar loop, with its branch and 12-byte stores, was
// 1.2 % of stm_fusion_benchmark's samples with AVX2.)
int vertexRow(const float* depth, int cols, float ifx, float cx, float ry, float* xyz);

// One sampled row of packSurface (depth_pyramid.cpp): the pixels 0, stride, 2 stride, ... of a vertex row
// and its normal row (x y z interleaved each) whose normal's x is not NaN, in order. countSurfaceRow counts
// them; packSurfaceRow writes them into the planes out[0..5] (x y z nx ny nz) from index 0 and returns how
// many it wrote, storing whole vectors while at least a vector of `room` (the row's count) is left, lane
// by lane after, so that rows packed side by side on several threads never write into each other's. Whole
// vectors for stride 1 and 2 (ICP's steps), one pixel at a time for others. (The scalar passes were 3 % of
// stm_fusion_benchmark's samples, 0.2 ms a frame on the 2-core EPYC VM.)
int countSurfaceRow(const float* normals, int cols, int stride);
int packSurfaceRow(const float* vertices, const float* normals, int cols, int stride, int room, float* const out[6]);

// One row of downsampleDepth (depth_pyramid.cpp) from the two rows of its 2x2 blocks: per block the mean of
// the pixels that are not <= 0 and within `gate` of the first such pixel (row 0 left, right, row 1 left,
// right), summed in that order; 0 where none. Does output pixels 0 to the returned x (exclusive) in whole
// vectors, with the scalar loop's results to the bit; the caller does the rest.
int downsampleDepthRow(const float* row0, const float* row1, int half_cols, float gate, float* out);

// One row of downsampleVertexMap (depth_pyramid.cpp) from the two rows of its 2x2 blocks (x y z
// interleaved): per block the mean of the vertices whose x is not NaN, summed in the block's order and
// scaled by 1 / count; NaN where none. Does output pixels 0 to the returned x (exclusive) in whole vectors,
// with the scalar loop's results to the bit; the caller does the rest.
int downsampleVertexRow(const float* row0, const float* row1, int half_cols, float* out);

// One row of ModelPyramid::packed from the model's vertices and normals (x y z each, interleaved):
// three words a pixel, (nx, ny), (nz, x), (y, z) in 16 bits each, the first in the low half; normals
// times kPackedNormalScale, vertices as (v - centre) * inv_unit, both rounded to nearest; (-32768, 0, 0,
// 0, 0, 0) where the vertex or the normal is missing (NaN) or the vertex is more than 32767 units away on
// an axis. Does pixels 0 to the returned x (exclusive) in whole vectors; the caller does the rest.
constexpr float kPackedNormalScale = 32767.0f;  // ModelPyramid::kPackedNormalScale
int packModelRow(const float* vertices, const float* normals, int cols, const float centre[3], float inv_unit,
                 int32_t* words);

// Normals of one row of a vertex map (x y z per pixel, NaN x where missing) with its rows above and below,
// as depth_pyramid.cpp's computeNormalMap: the cross product of the row's and the column's differences
// (central, one-sided across a depth edge), unit, turned towards the viewpoint; NaN where no difference
// qualifies on an axis or the cross product vanishes. Does pixels 1 to the returned x (exclusive) in whole
// vectors (never the last pixel, which has no right neighbour); the caller does the rest.
int normalRow(const float* up, const float* row, const float* down, int cols, const float viewpoint[3],
              float max_edge_sq, float* normals);

}  // namespace fusion_kernels
}  // namespace stm
