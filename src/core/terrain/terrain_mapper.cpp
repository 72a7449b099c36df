#include "stereo_terrain_mapping/core/terrain/terrain_mapper.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "src/core/terrain/terrain_kernels.h"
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
  c.lip_margin_px = std::min(10, std::max(0, c.lip_margin_px));
  c.step_gap_cells = std::min(20, std::max(0, c.step_gap_cells));
  c.step_gap_facing_cells = std::min(20, std::max(0, c.step_gap_facing_cells));
  c.step_gap_min_step_m = std::max(0.001, c.step_gap_min_step_m);
  c.step_gap_split = std::min(0.9, std::max(0.1, c.step_gap_split));
  c.edge_raise = std::min(1.0, std::max(0.0, c.edge_raise));
  c.rim_erosion_cells = std::min(10, std::max(0, c.rim_erosion_cells));
  c.rim_lookahead_cells = std::min(50, std::max(1, c.rim_lookahead_cells));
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

bool TerrainMapper::setConfig(const TerrainConfig& config) {
  const TerrainConfig repaired = repairTerrainConfig(config);
  const bool rebuild = !sameGeometry(repaired.map, config_.map);
  config_ = repaired;
  if (rebuild) {
    map_ = HeightMap(config_.map);
    has_update_ = false;
  } else {
    map_.setFusionParameters(config_.map);  // the noise model and gate apply from the next cloud on
  }
  return rebuild;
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
                                         const Eigen::Isometry3d& T_grid_base, const uint8_t* normals,
                                         int organised_width) {
  TerrainUpdateStats stats;
  const auto t0 = std::chrono::steady_clock::now();
  stats.cells_cleared = centreOn(T_grid_base);
  sensor_in_grid_ = sensor_in_grid;
  stats.points_in = n;
  stats.decimation = n > config_.max_points ? static_cast<int>((n + config_.max_points - 1) / config_.max_points) : 1;
  const Eigen::Matrix3f R = T_grid_points.linear().cast<float>();
  const Eigen::Vector3f t = T_grid_points.translation().cast<float>();
  const Eigen::Vector3f sensor = sensor_in_grid.cast<float>();
  const float s0 = static_cast<float>(config_.map.sigma0_m), k = static_cast<float>(config_.map.sigma_per_m);
  const size_t used = (n + stats.decimation - 1) / stats.decimation;
  const size_t step = step_bytes * stats.decimation;
  stats.points_used = used;
  // Two passes, both on all cores. First, per point (chunks of the cloud in parallel): its storage cell,
  // height and variance, appended to the bucket of the band of storage rows the cell is in. Second, the
  // fusion, one band per thread, each reading only its own buckets: no two threads touch one cell, no
  // lock is needed, and no point is read twice. The buckets keep their memory from frame to frame.
  // (One pass on one core spent about 26 ns a point here; this, with the first pass in terrain_kernels,
  // about 4 on two.)
  map_.beginFrame();
  const int bands = std::min(kMaxBands, std::max(1, cv::getNumThreads()));
  const int chunks = bands * 4;
  const long row_cells = map_.cellsX();
  const long band_cells = row_cells * ((map_.cellsY() + bands - 1) / bands);
  buckets_.resize(static_cast<size_t>(chunks) * bands);
  bucket_fill_.assign(static_cast<size_t>(chunks) * bands, 0);
  // n_grid.z = row 2 of R times n: one dot product per point.
  const Eigen::Vector3f up_in_points = R.row(2).transpose();
  const float min_normal_z = static_cast<float>(std::cos(config_.max_normal_tilt_deg * M_PI / 180.0));
  const uint8_t* lip = nullptr;
  if (normals) {
    lip = lipMask(xyz, normals, n, step_bytes, organised_width, T_grid_points, up_in_points, min_normal_z);
  } else {  // no risers known in this cloud: no step gaps
    clearRisers();
  }
  const float var0 = s0 * s0, k2 = k * k;
  std::vector<size_t> steep(chunks, 0);
  terrain_kernels::PointTransform pt;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pt.R[3 * r + c] = R(r, c);
    pt.t[r] = t[r];
    pt.sensor[r] = sensor[r];
    pt.up[r] = up_in_points[r];
  }
  pt.var0 = var0;
  pt.k2 = k2;
  pt.min_normal_z = min_normal_z;
  pt.grid = map_.storageLayout();
  pt.bands = bands;
  static_assert(kMaxBands == terrain_kernels::kMaxBands, "the mapper's bands are the kernel's");
  for (int b = 0; b < bands; ++b) pt.band_start[b] = static_cast<int32_t>(b * band_cells);
  cv::parallel_for_(cv::Range(0, chunks), [&](const cv::Range& range) {
    for (int c = range.start; c < range.end; ++c) {
      const size_t i0 = used * c / chunks, i1 = used * (c + 1) / chunks;
      // Buckets sized for the worst case (every point in one band) plus a vector's spill.
      terrain_kernels::BandBucket out[kMaxBands];
      for (int b = 0; b < bands; ++b) {
        Bucket& bucket = buckets_[static_cast<size_t>(c) * bands + b];
        if (bucket.cell.size() < i1 - i0 + 16) {
          bucket.cell.resize(i1 - i0 + 16);
          bucket.z.resize(i1 - i0 + 16);
          bucket.var.resize(i1 - i0 + 16);
        }
        out[b] = {bucket.cell.data(), bucket.z.data(), bucket.var.data(), 0};
      }
      steep[c] = terrain_kernels::bucketPoints(xyz, normals, lip, static_cast<size_t>(stats.decimation), i0, i1, step,
                                               pt, out);
      for (int b = 0; b < bands; ++b) bucket_fill_[static_cast<size_t>(c) * bands + b] = out[b].count;
    }
  });
  for (size_t v : steep) stats.steep += v;
  std::vector<size_t> fused(bands, 0);
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int b = range.start; b < range.end; ++b) {
      size_t f = 0;
      for (int c = 0; c < chunks; ++c) {
        const size_t k = static_cast<size_t>(c) * bands + b;
        const Bucket& p = buckets_[k];
        for (size_t i = 0; i < bucket_fill_[k]; ++i) f += map_.fuseAt(static_cast<size_t>(p.cell[i]), p.z[i], p.var[i]);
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

void TerrainMapper::clearRisers() {
  const cv::Size grid(map_.cellsX(), map_.cellsY());
  if (riser_.size() != grid || riser_.type() != CV_32FC2) {
    riser_ = cv::Mat::zeros(grid, CV_32FC2);
  } else {  // only the cells the last cloud's risers touched (a few thousand), not the whole 1.3 MB
    cv::Vec2f* cells = riser_.ptr<cv::Vec2f>(0);
    for (int i : riser_cells_) cells[i] = cv::Vec2f(0.0f, 0.0f);
  }
  riser_cells_.clear();
  riser_points_ = 0;
}

const uint8_t* TerrainMapper::lipMask(const uint8_t* xyz, const uint8_t* normals, size_t n, size_t step_bytes,
                                      int width, const Eigen::Isometry3d& T_grid_points, const Eigen::Vector3f& up,
                                      float min_normal_z) {
  clearRisers();
  if (config_.lip_margin_px <= 0 || width <= 0 || n == 0 || n % static_cast<size_t>(width) != 0) return nullptr;
  const int rows = static_cast<int>(n / width);
  lip_mask_.create(rows, width, CV_8UC1);
  cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& band) {
    for (int v = band.start; v < band.end; ++v) {
      uint8_t* m = lip_mask_.ptr<uint8_t>(v);
      for (int u = 0; u < width; ++u) {
        float nv[3];
        std::memcpy(nv, normals + (static_cast<size_t>(v) * width + u) * step_bytes, sizeof(nv));
        const float z = std::fabs(up.x() * nv[0] + up.y() * nv[1] + up.z() * nv[2]);
        m[u] = z < min_normal_z ? 255 : 0;  // NaN normals (no neighbours) are not steep
      }
    }
  });
  // A riser's face is a steep region pixels wide; a lone steep pixel is noise in the model's normals
  // (on stereo depth, a few in a hundred on level ground). The opening keeps the regions, then the
  // dilation reaches the lip and the foot on either side.
  static const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3));
  cv::morphologyEx(lip_mask_, lip_mask_, cv::MORPH_OPEN, k3);
  // Where the risers stand: the cells under their points (one thread; a few thousand points).
  const Eigen::Isometry3f T = T_grid_points.cast<float>();
  for (int v = 0; v < rows; ++v) {
    const uint8_t* m = lip_mask_.ptr<uint8_t>(v);
    for (int u = 0; u < width; ++u) {
      if (!m[u]) continue;
      float p[3];
      std::memcpy(p, xyz + (static_cast<size_t>(v) * width + u) * step_bytes, sizeof(p));
      const Eigen::Vector3f q = T * Eigen::Vector3f(p[0], p[1], p[2]);
      int ix, iy;
      if (q.allFinite() && map_.cellOf(q.x(), q.y(), &ix, &iy)) {
        cv::Vec2f& cell = riser_.at<cv::Vec2f>(iy, ix);
        if (cell[1] == 0.0f) riser_cells_.push_back(iy * riser_.cols + ix);
        cell += cv::Vec2f(q.z(), 1.0f);
        ++riser_points_;
      }
    }
  }
  const int m = config_.lip_margin_px;
  cv::dilate(lip_mask_, lip_mask_, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * m + 1, 2 * m + 1)));
  return lip_mask_.data;
}

void TerrainMapper::recompute(const Eigen::Isometry3d& T_grid_base) {
  centreOn(T_grid_base);
  TerrainUpdateStats stats;
  filterAndCost(&stats);
}

void TerrainMapper::filterAndCost(TerrainUpdateStats* stats) {
  auto t0 = std::chrono::steady_clock::now();
  // All on member buffers, allocated once: the fused heights are copied out of the rolling storage into
  // raw_ (logical order), which keeps them, and filled_, filled in place.
  map_.copyHeights(&raw_, &filled_);
  // The step gaps first, on this cloud's risers: the hole filler's previous values would otherwise hold
  // the first fill of a gap for good.
  // (None without risers: a cloud without normals, or none steep; nor after the grid was rebuilt.)
  const Eigen::Vector2f sensor_cell = ((sensor_in_grid_.head<2>() - map_.origin()) / map_.resolutionM()).cast<float>();
  if (riser_points_ > 0 && riser_.size() == filled_.size()) {
    const StepGapFacing facing{config_.step_gap_facing_cells, sensor_cell.x(), sensor_cell.y()};
    stats->step_gaps_filled = fillStepGaps(&filled_, riser_, config_.step_gap_cells,
                                           static_cast<float>(config_.step_gap_min_step_m),
                                           static_cast<float>(config_.step_gap_split), &gap_scratch_, &facing);
  }
  // The hole filler's input, which the edge raising below reads as this update's own cells: the fused
  // heights as they are unless step gaps were filled.
  const cv::Mat* observed = &raw_;
  if (stats->step_gaps_filled > 0) {
    filled_.copyTo(gap_filled_);
    observed = &gap_filled_;
  }
  if (config_.holes_from_previous) map_.copyFiltered(&previous_);
  stats->holes_filled = fillHeightHoles(&filled_, config_.holes_from_previous ? previous_ : cv::Mat(),
                                        config_.hole_min_neighbours);
  // speckle_max_size counts as "fewer than": regions of at most max_size - 1 cells go.
  stats->speckles_removed = removeSpeckles(&filled_, config_.speckle_max_size - 1,
                                           static_cast<float>(config_.speckle_max_diff_m), &speckle_scratch_);
  stats->rim_cells_removed = erodeOcclusionRims(&filled_, sensor_cell, config_.rim_erosion_cells,
                                                config_.rim_lookahead_cells, 0.02f, &rim_mask_);
  // Raised: this update's own cells (fused, or filled from this cloud's risers: the hole filler's input),
  // not those held from the last filtered map, which were raised then.
  stats->cells_raised = raiseCellsBelowSteps(&filled_, *observed, static_cast<float>(config_.edge_raise),
                                             static_cast<float>(config_.step_gap_min_step_m));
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
