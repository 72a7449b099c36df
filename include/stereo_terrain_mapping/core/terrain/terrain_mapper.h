// The terrain stage end to end, ROS-free: points in, filtered height map, cost map and footholds out.
//
// Frames. The grid lies in a gravity-aligned frame (z up; the nodelet's `map`), centred on the robot and a
// little ahead of it, and rolls as the robot walks: elevation_mapping's robot-centric map. Eq. 3 of the
// paper, X_f = P^-1 C X_i, moves the surface from the initial camera frame into the robot frame; here tf's
// chain map -> base_link -> ... -> camera holds C (the camera's initial pose in the robot frame) and the
// mapping's estimate holds P, and robotFromInitialCamera() is the equation itself.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/speckle_filter.h"
#include "stereo_terrain_mapping/core/terrain/cost_map.h"
#include "stereo_terrain_mapping/core/terrain/foothold_selection.h"
#include "stereo_terrain_mapping/core/terrain/height_map.h"

namespace stm {

// Eq. 3: C_now, the camera's current pose in the robot frame (fixed on a rigid head; with the PTU it
// follows the joints), and P, the camera's current pose in the initial camera frame: X_robot = C_now P^-1
// X_initial_camera. (The paper writes P^-1 C with P expressed in the robot frame, P_robot = C P C^-1: the
// same transform.)
inline Eigen::Isometry3d robotFromInitialCamera(const Eigen::Isometry3d& C_now, const Eigen::Isometry3d& P) {
  return C_now * P.inverse();
}

struct TerrainConfig {
  HeightMapConfig map;
  double ahead_m = 0.5;            // grid centre ahead of base_link along its heading, metres
  size_t max_points = 400000;      // larger clouds are decimated to about this many points (bounded time)
  double max_normal_tilt_deg = 35.0;  // with normals: points on steeper surfaces are left out
  // With normals in an organised cloud (a ray cast): points this close, in the cloud's pixels, to a steep
  // region of at least 3x3 pixels are left out too (0 = off). Next to a riser's face, the fused model rounds
  // the step's lip and its foot over about a voxel: heights there are a ramp that is neither level.
  int lip_margin_px = 2;
  bool holes_from_previous = true; // the paper's temporal part: a hole takes the last filtered value
  int hole_min_neighbours = 5;     // else the median of at least this many known 3x3 neighbours (a majority:
                                   // interior holes are filled, the map's borders do not grow)
  int speckle_max_size = 50;       // after filling: connected regions smaller than this (cells) are removed
  double speckle_max_diff_m = 0.03;  // neighbours closer than this in height are connected
  // First of the filters, before the holes: an unknown gap up to step_gap_cells wide between two known
  // levels more than step_gap_min_step_m apart (along x or y), with a riser's points in it, is filled with
  // the two levels, split where the riser's points climb past step_gap_split of the step. 1: a single
  // cell in any direction. Wider runs only where the riser faces the sensor (step_gap_facing_cells): across
  // the line of sight the riser is seen side-on and its few points place the split badly. On the
  // stepping-stones bag the 1480 cells that such runs up to 6 wide were filled with had 35.5 mm RMS error,
  // 28 % of the map's squared error (RMSE 9.58 -> 7.96 mm with 1; stairs 4.88 -> 4.75 mm, 130 -> 122 edge
  // crossings placed, their mean error 3.86 -> 3.81 mm; 2026-12-25).
  int step_gap_cells = 1;
  // Wider gaps at the foot of a riser that faces the sensor, seen along the line of sight (StepGapFacing,
  // height_filters.h): the matcher's error at a riser lies along the ray, so the foot it leaves without
  // points is radial (SAD: 1-3 cells; the semi-global mode, which smooths across the crease: 8-10).
  int step_gap_facing_cells = 6;
  double step_gap_min_step_m = 0.03;
  double step_gap_split = 0.5;
  int rim_erosion_cells = 4;       // then cells this close to unseen ground behind them (occlusion rims)
  int rim_lookahead_cells = 10;    // are left unknown, unless a step up follows within this many cells
  // Then a cell next to (along x or y) one higher by more than step_gap_min_step_m is raised by this
  // fraction of the difference: in a surface fused from stereo a step's place is good to about a cell,
  // so the cell below it may hold its edge (a cell's height is its highest point). 0 for sharp input.
  double edge_raise = 0.4;
  int smooth_radius_cells = 2;     // bilateral window half side, cells (0 = no smoothing)
  double smooth_sigma_space_cells = 1.5;
  double smooth_sigma_height_m = 0.01;  // steps well above this stay sharp
  double stance_height_m = 0.55;   // base_link above the ground it stands on: the ground level
  CostMapConfig cost;
  LegConfig legs;
};

TerrainConfig repairTerrainConfig(TerrainConfig c);

struct TerrainUpdateStats {
  size_t points_in = 0;    // points offered
  size_t points_used = 0;  // after decimation
  size_t fused = 0;        // landed in the grid and passed the gate
  size_t steep = 0;        // left out for their normal (or a steep neighbour's, lip_margin_px)
  int decimation = 1;      // every decimation-th point used
  int cells_cleared = 0;   // by the roll
  int holes_filled = 0;
  int step_gaps_filled = 0;
  int cells_raised = 0;
  int speckles_removed = 0;
  int rim_cells_removed = 0;
  double fuse_ms = 0.0, filter_ms = 0.0, cost_ms = 0.0;
};

class TerrainMapper {
 public:
  explicit TerrainMapper(const TerrainConfig& config = TerrainConfig());

  const TerrainConfig& config() const { return config_; }
  // New parameters; the grid is rebuilt (and forgotten) only when its geometry changes. Returns whether it was.
  bool setConfig(const TerrainConfig& config);
  void clear();

  // Fuses n points (x, y, z floats at xyz + k * step_bytes, in some frame F; non-finite ones skipped),
  // T_grid_points: F in the grid's frame. sensor_in_grid: where they were seen from. T_grid_base: the robot
  // now (centres the grid, sets the ground level and the heading for the cost map). Then filters and costs.
  // normals (optional, same layout and step, unit vectors): points whose surface is steeper than
  // max_normal_tilt_deg (a riser's face, the rounded lip of a step in the fused model) are not heights a
  // foot stands on and are left out. organised_width (> 0: the cloud is an image this many points wide,
  // row after row): with normals, points near a steep region are left out as well (lip_margin_px).
  TerrainUpdateStats update(const uint8_t* xyz, size_t n, size_t step_bytes, const Eigen::Isometry3d& T_grid_points,
                            const Eigen::Vector3d& sensor_in_grid, const Eigen::Isometry3d& T_grid_base,
                            const uint8_t* normals = nullptr, int organised_width = 0);
  // Re-filters and re-costs without new points (after setConfig, or a new robot pose).
  void recompute(const Eigen::Isometry3d& T_grid_base);

  const HeightMap& map() const { return map_; }
  const cv::Mat& rawHeights() const { return raw_; }        // fused, before filtering (NaN unknown)
  const cv::Mat& heights() const { return filtered_; }      // filled and smoothed
  void copyVariances(cv::Mat* variances) const { map_.copyVariances(variances); }  // on request only
  const cv::Mat& cost() const { return cost_; }             // [0, 100]
  Eigen::Vector2d origin() const { return map_.origin(); }  // grid corner in the grid's frame
  double resolutionM() const { return map_.resolutionM(); }
  double groundLevelM() const { return ground_level_m_; }
  const Eigen::Isometry3d& T_grid_base() const { return T_grid_base_; }
  bool empty() const { return !has_update_; }

  std::array<Foothold, 4> footholds(double step_length_m) const;

 private:
  int centreOn(const Eigen::Isometry3d& T_grid_base);
  void filterAndCost(TerrainUpdateStats* stats);
  // The lip mask of an organised cloud with normals (lip_margin_px), null when it does not apply; marks
  // the steep regions' points (|n . up| below min_normal_z), per cell, in riser_.
  const uint8_t* lipMask(const uint8_t* xyz, const uint8_t* normals, size_t n, size_t step_bytes, int width,
                         const Eigen::Isometry3d& T_grid_points, const Eigen::Vector3f& up, float min_normal_z);
  void clearRisers();  // riser_ back to zeros for the grid's size

  TerrainConfig config_;
  HeightMap map_;
  cv::Mat raw_, filled_, previous_, filtered_, cost_, rim_mask_, lip_mask_, gap_scratch_, gap_filled_;
  cv::Mat riser_;  // logical cells: the last cloud's steep regions' (risers') heights summed, and their count
  size_t riser_points_ = 0;      // the points summed in riser_
  std::vector<int> riser_cells_;  // the cells they fell in (row-major index), to clear only those
  SpeckleScratch speckle_scratch_;
  CostMapBuffers cost_buffers_;
  struct Bucket {  // one chunk's points that land in one band of storage rows
    std::vector<int32_t> cell;  // storage index
    std::vector<float> z, var;
  };
  static constexpr int kMaxBands = 64;  // terrain_kernels::kMaxBands
  std::vector<Bucket> buckets_;  // [chunk * bands + band]
  std::vector<size_t> bucket_fill_;              // points in each
  Eigen::Isometry3d T_grid_base_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d sensor_in_grid_ = Eigen::Vector3d::Zero();  // of the last update
  double ground_level_m_ = 0.0;
  bool has_update_ = false;
};

}  // namespace stm
