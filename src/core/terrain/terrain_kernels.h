// The terrain mapper's per-point loop (where each point of a cloud lands in the height map), vectorised
// with Highway and picked at run time like the SAD matcher's kernels (sad_kernels.h): 16 points a step
// with AVX-512, 8 with AVX2, 4 with SSE. Private to terrain_mapper.cpp.
#pragma once

#include <cstddef>
#include <cstdint>

#include "stereo_terrain_mapping/core/terrain/height_map.h"

namespace stm {
namespace terrain_kernels {

constexpr int kMaxBands = 64;

struct PointTransform {
  float R[9], t[3];   // grid <- points, row major
  float sensor[3];    // where the points were seen from, grid frame
  float up[3];        // the grid's z axis in the points' frame, for the normals' tilt
  float var0, k2;     // variance = var0 + k2 * range^2
  float min_normal_z; // |n . up| below this: too steep, skipped
  HeightMap::StorageLayout grid;  // storageIndexOf's arithmetic, done here a vector of points at a time
  int bands;
  int32_t band_start[kMaxBands];  // first storage index of each band of rows
};

// One band's output: storage cell, height and variance of each point, appended at count. Each array must
// have room for the points given plus 16.
struct BandBucket {
  int32_t* cell;
  float *z, *var;
  size_t count;
};

// Points i0..i1-1 of the cloud (xyz: three floats at each point's start, step bytes apart; normals the
// same or null; drop: one byte per point, drop_step bytes apart, or null). Points that are not finite, off
// the grid, too steep or marked in drop are left out; returns how many were too steep or marked.
size_t bucketPoints(const uint8_t* xyz, const uint8_t* normals, const uint8_t* drop, size_t drop_step, size_t i0,
                    size_t i1, size_t step, const PointTransform& p, BandBucket* buckets);

}  // namespace terrain_kernels
}  // namespace stm
