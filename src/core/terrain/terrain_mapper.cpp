#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/terrain/height_filters.h"

namespace stm {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool sameGeometry(const HeightMapConfig& a, const HeightMapConfig& b) {
  return a.cells_x == b.cells_x && a.cells_y == b.cells_y && a.resolution_m == b.resolution_m;
}

}  // namespace

TerrainConfig repairTerrainConfig(TerrainConfig c) {
  c.map.resolution_m = std::min(1.0, std::max(0.001, c.map.resolution_m));
  c.map.cells_x = std::min(4000, std::max(8, c.map.cells_x));
  c.map.cells_y = std::min(4000, std::max(8, c.map.cells_y));
  c.map.sigma0_m = std::max(1e-4, c.map.sigma0_m);
  c.map.sigma_per_m = std::max(0.0, c.map.sigma_per_m);
  c.map.gate_sigmas = std::max(1.0, c.map.gate_sigmas);
  c.map.max_rejections = std::min(255, std::max(1, c.map.max_rejections));
  c.max_points = std::max<size_t>(1000, c.max_points);
  c.max_normal_tilt_deg = std::min(90.0, std::max(0.0, c.max_normal_tilt_deg));
  c.hole_min_neighbours = std::min(8, std::max(1, c.hole_min_neighbours));
  c.speckle_max_size = std::max(0, c.speckle_max_size);
  c.speckle_max_diff_m = std::max(0.001, c.speckle_max_diff_m);
  c.smooth_radius_cells = std::min(10, std::max(0, c.smooth_radius_cells));
  c.smooth_sigma_space_cells = std::max(0.1, c.smooth_sigma_space_cells);
  c.smooth_sigma_height_m = std::max(1e-4, c.smooth_sigma_height_m);
  c.cost = repairCostMapConfig(c.cost);
  c.legs.max_extension_m = std::max(0.0, c.legs.max_extension_m);
  c.legs.max_retraction_m = std::min(c.legs.nominal_leg_m, std::max(0.0, c.legs.max_retraction_m));
  c.legs.search_radius_m = std::max(c.map.resolution_m, c.legs.search_radius_m);
  c.legs.distance_weight = std::max(0.0, c.legs.distance_weight);
  return c;
}

TerrainMapper::TerrainMapper(const TerrainConfig& config)
    : config_(repairTerrainConfig(config)), map_(config_.map) {}

void TerrainMapper::setConfig(const TerrainConfig& config) {
  const TerrainConfig repaired = repairTerrainConfig(config);
  const bool rebuild = !sameGeometry(repaired.map, config_.map);
  config_ = repaired;
  if (rebuild) {
    map_ = HeightMap(config_.map);
    has_update_ = false;
  }
}

void TerrainMapper::clear() {
  map_.clear();
  has_update_ = false;
}

int TerrainMapper::centreOn(const Eigen::Isometry3d& T_grid_base) {
  T_grid_base_ = T_grid_base;
  const double yaw = headingOf(T_grid_base);
  const Eigen::Vector2d centre =
      T_grid_base.translation().head<2>() + config_.ahead_m * Eigen::Vector2d(std::cos(yaw), std::sin(yaw));
  ground_level_m_ = T_grid_base.translation().z() - config_.stance_height_m;
  return map_.moveTo(centre);
}

TerrainUpdateStats TerrainMapper::update(const uint8_t* xyz, size_t n, size_t step_bytes,
                                         const Eigen::Isometry3d& T_grid_points, const Eigen::Vector3d& sensor_in_grid,
                                         const Eigen::Isometry3d& T_grid_base, const uint8_t* normals) {
  TerrainUpdateStats stats;
  const auto t0 = std::chrono::steady_clock::now();
  stats.cells_cleared = centreOn(T_grid_base);
  stats.points_in = n;
  stats.decimation = n > config_.max_points ? static_cast<int>((n + config_.max_points - 1) / config_.max_points) : 1;
  const Eigen::Matrix3f R = T_grid_points.linear().cast<float>();
  const Eigen::Vector3f t = T_grid_points.translation().cast<float>();
  const Eigen::Vector3f sensor = sensor_in_grid.cast<float>();
  const float s0 = static_cast<float>(config_.map.sigma0_m), k = static_cast<float>(config_.map.sigma_per_m);
  const size_t used = (n + stats.decimation - 1) / stats.decimation;
  const size_t step = step_bytes * stats.decimation;
  stats.points_used = used;
  // Two passes, both on all cores. First, per point: its storage cell (-1: not finite or outside) and its
  // variance, into buffers kept from frame to frame. Second, the fusion, by bands of storage rows: every
  // band scans the list and fuses only its own cells, so no two threads touch one cell and no lock is
  // needed. (One pass on one core spent about 26 ns a point here.)
  map_.beginFrame();
  cells_.resize(used);
  z_.resize(used);
  var_.resize(used);
  const int chunks = std::max(1, cv::getNumThreads()) * 4;
  // n_grid.z = row 2 of R times n: one dot product per point.
  const Eigen::Vector3f up_in_points = R.row(2).transpose();
  const float min_normal_z = static_cast<float>(std::cos(config_.max_normal_tilt_deg * M_PI / 180.0));
  std::vector<size_t> steep(chunks, 0);
  cv::parallel_for_(cv::Range(0, chunks), [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c) {
      const size_t i0 = used * c / chunks, i1 = used * (c + 1) / chunks;
      for (size_t i = i0; i < i1; ++i) {
        float v[3];
        std::memcpy(v, xyz + i * step, sizeof(v));  // PointCloud2 fields carry no alignment promise
        const Eigen::Vector3f q = R * Eigen::Vector3f(v[0], v[1], v[2]) + t;
        // Finite iff the sum is (inf - inf and NaN are NaN): one test instead of three library calls.
        const float sum = v[0] + v[1] + v[2];
        long s = sum - sum == 0.0f ? map_.storageIndexOf(q.x(), q.y()) : -1;
        if (normals && s >= 0) {
          float nv[3];
          std::memcpy(nv, normals + i * step, sizeof(nv));
          // |n_z|: the model's normals face the camera, up or down does not matter here.
          if (std::fabs(up_in_points.dot(Eigen::Vector3f(nv[0], nv[1], nv[2]))) < min_normal_z) {
            s = -1;
            ++steep[c];
          }
        }
        cells_[i] = static_cast<int32_t>(s);
        z_[i] = q.z();
        // Range-dependent variance: (k * range)^2 grows with range squared, as stereo depth error does with
        // depth (to first order, per metre of range).
        var_[i] = s0 * s0 + k * k * (q - sensor).squaredNorm();
      }
    }
  });
  for (size_t v : steep) stats.steep += v;
  const int bands = std::max(1, cv::getNumThreads());
  std::vector<size_t> fused(bands, 0);
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      // Bands of whole storage rows, so a band is a contiguous index range.
      const long row = map_.cellsX(), rows = map_.cellsY();
      const long lo = row * (rows * b / bands), hi = row * (rows * (b + 1) / bands);
      size_t f = 0;
      for (size_t i = 0; i < used; ++i) {
        const long s = cells_[i];
        if (s < lo || s >= hi) continue;
        f += map_.fuseAt(static_cast<size_t>(s), z_[i], var_[i]);
      }
      fused[b] = f;
    }
  });
  for (size_t f : fused) stats.fused += f;
  stats.fuse_ms = msSince(t0);
  has_update_ = true;
  filterAndCost(&stats);
  return stats;
}

void TerrainMapper::recompute(const Eigen::Isometry3d& T_grid_base) {
  centreOn(T_grid_base);
  TerrainUpdateStats stats;
  filterAndCost(&stats);
}

void TerrainMapper::filterAndCost(TerrainUpdateStats* stats) {
  auto t0 = std::chrono::steady_clock::now();
  // All on member buffers, allocated once: the fused heights are copied out of the rolling storage into
  // filled_ (logical order) and filled in place; the filler's scratch, raw_, keeps the unfilled input.
  map_.copyHeights(&filled_);
  if (config_.holes_from_previous) map_.copyFiltered(&previous_);
  stats->holes_filled = fillHeightHoles(&filled_, config_.holes_from_previous ? previous_ : cv::Mat(),
                                        config_.hole_min_neighbours, &raw_);
  stats->speckles_removed = removeHeightSpeckles(&filled_, config_.speckle_max_size, config_.speckle_max_diff_m,
                                                 &speckle_buffer_, &speckle_scratch_);
  if (config_.smooth_radius_cells > 0)
    smoothHeights(filled_, config_.smooth_radius_cells, config_.smooth_sigma_space_cells, config_.smooth_sigma_height_m,
                  &filtered_);
  else
    filled_.copyTo(filtered_);
  map_.storeFiltered(filtered_);
  stats->filter_ms = msSince(t0);
  t0 = std::chrono::steady_clock::now();
  computeCostMap(filtered_, map_.resolutionM(), headingOf(T_grid_base_), ground_level_m_, config_.cost, &cost_buffers_,
                 &cost_);
  stats->cost_ms = msSince(t0);
}

std::array<Foothold, 4> TerrainMapper::footholds(double step_length_m) const {
  if (filtered_.empty()) return {};
  return selectFootholds(filtered_, cost_, origin(), resolutionM(), T_grid_base_, step_length_m, config_.legs);
}

}  // namespace stm
