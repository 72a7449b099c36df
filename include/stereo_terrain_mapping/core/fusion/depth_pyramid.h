// Depth preprocessing for ICP: a bilateral filter, a 3-level pyramid, and per level a vertex map and a
// normal map. Vertex and normal maps are CV_32FC3; an invalid entry has NaN in its first channel.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"
#include "stereo_terrain_mapping/core/fusion/fusion_config.h"

namespace stm {

constexpr int kPyramidLevels = 3;

struct SurfaceLevel {
  PinholeCamera camera;  // intrinsics at this level
  cv::Mat vertices;      // CV_32FC3
  cv::Mat normals;       // CV_32FC3, unit length, facing the viewpoint
};

// Depth in metres (CV_32FC1) with 0, NaN or out-of-range values set to 0, the filter's "no measurement".
void sanitizeDepth(const cv::Mat& depth_m, double min_depth_m, double max_depth_m, cv::Mat* clean_m);

// Edge-preserving smoothing of a depth map where 0 means missing: missing pixels stay missing and do not
// pull their neighbours towards zero (cv::bilateralFilter would). bilateralFilterMissing with missing = 0.
void bilateralFilterDepth(const cv::Mat& depth_m, int radius_px, double sigma_space_px, double sigma_depth_m,
                          cv::Mat* filtered_m);

// Half resolution: each output pixel averages the valid pixels of its 2x2 block that lie within three depth
// sigmas of the block's first valid pixel (KinFu's pyrDown, on 2x2 instead of 5x5).
void downsampleDepth(const cv::Mat& depth_m, double sigma_depth_m, cv::Mat* half_m);

// Back-projects a depth map into camera-frame vertices.
void computeVertexMap(const cv::Mat& depth_m, const PinholeCamera& camera, cv::Mat* vertices);

// The pixels ICP samples at a step s: row r of the grid is image row r s + o(r), its columns o(r), o(r) + s,
// .... Plain (o = 0): every s-th pixel of every s-th row. Balanced (FusionConfig::icp_balanced_samples):
// o(r) = 1 on odd rows of the grid where s is even. The model is ray cast at half resolution
// (FusionConfig::raycast_level 1), whose pixel k is centred on full-resolution pixel 2k + 0.5, so an even
// pixel projects a quarter of a model pixel before a centre and an odd one a quarter after it. With an even
// s the plain grid's samples are all even and round to the same side, drawing the model's points half a
// pixel right and down of the measured ones: a still camera fed one EuRoC pair 40 times drifts 1.7 mm and
// 0.08 deg (0.4 mm and 0.01 deg balanced; test_euroc_tracking). Balanced, half the samples are odd in x
// and in y (an odd s alternates by itself).
struct SampleGrid {
  int step = 1;
  bool balanced = false;
  int offset(int grid_row) const { return balanced && step % 2 == 0 ? (grid_row & 1) : 0; }
  int row(int grid_row) const { return grid_row * step + offset(grid_row); }
  bool samplesRow(int y) const { return step <= 1 || y % step == offset(y / step); }
  bool operator==(const SampleGrid& o) const { return step == o.step && balanced == o.balanced; }
};

// Normals from central differences of the vertex map (one-sided across a depth edge), flipped to face
// `viewpoint` (the camera centre in the vertices' frame). A pixel with no neighbour within max_edge_m on an
// image axis (an isolated pixel, or one between two depth discontinuities) gives no normal. With a grid
// of step > 1 only the rows it samples are computed, the others are NaN.
void computeNormalMap(const cv::Mat& vertices, const Eigen::Vector3f& viewpoint, float max_edge_m,
                      cv::Mat* normals, const SampleGrid& rows = SampleGrid());

// Half resolution of a vertex map: mean of the valid vertices of each 2x2 block (KinFu's resizeVMap).
void downsampleVertexMap(const cv::Mat& vertices, cv::Mat* half);

// A level's pixels with both a vertex and a normal (those of the sample grid), planar: x y z
// nx ny nz, each `padded` floats, readable a whole vector past `count` (nx NaN there). ICP reads them so
// (fusion_kernels::IcpBatch): contiguous loads where gathers from the vertex and normal maps were a
// quarter of ICP's time.
struct PackedSurface {
  std::vector<float> data;
  int count = 0, padded = 0;
  SampleGrid grid;
  const float* plane(int i) const { return data.data() + static_cast<size_t>(i) * padded; }
};
void packSurface(const SurfaceLevel& level, const SampleGrid& grid, PackedSurface* out);
// The pixel step ICP samples each level at: icp_fine_stride, icp_mid_stride, then 1 (at least 1 each).
std::array<int, kPyramidLevels> icpStrides(const FusionConfig& config);
// Those steps' grids, balanced as FusionConfig::icp_balanced_samples says.
std::array<SampleGrid, kPyramidLevels> icpSampleGrids(const FusionConfig& config);

class DepthPyramid {
 public:
  // depth_m: CV_32FC1 metres; values outside the config's range, NaN and 0 are missing.
  void build(const cv::Mat& depth_m, const PinholeCamera& camera, const FusionConfig& config);

  const SurfaceLevel& level(int i) const { return levels_[i]; }
  // The sanitised, unfiltered full-resolution depth: integration uses it, as KinFu does.
  const cv::Mat& rawDepth() const { return raw_; }
  const cv::Mat& filteredDepth(int level = 0) const { return depth_[level]; }
  // Pixels of the finest level with both a vertex and a normal. Its normals exist only on the rows ICP
  // samples (icpSampleGrids' first): counted there, times the stride.
  int validCount() const { return valid_count_; }
  // Level i packed for ICP at icpStrides(config)[i]; a level's normals exist only on the rows sampled.
  const PackedSurface& packed(int i) const { return packed_[i]; }

 private:
  cv::Mat raw_;
  std::array<cv::Mat, kPyramidLevels> depth_;
  std::array<SurfaceLevel, kPyramidLevels> levels_;
  std::array<PackedSurface, kPyramidLevels> packed_;
  int valid_count_ = 0;
};

}  // namespace stm
