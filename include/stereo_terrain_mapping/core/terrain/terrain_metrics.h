// The terrain stage against a known scene: height error, where the step edges ended up, the costs on and
// away from edges, and whether a foothold sits on an edge. Used by the tests (core and rostest) and the
// demo's report, so that all three judge by the same rules.
#pragma once

#include <functional>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace stm {

struct TerrainMetricsConfig {
  double max_range_m = 2.0;          // only cells within this horizontal distance of the camera
  double edge_jump_m = 0.05;         // a true height change above this between neighbouring cells is an edge
  double edge_search_m = 0.03;       // the estimated edge is looked for within this of the true one
  // A tread cell: the true height within tread_clearance varies < tread_flatness, and every cell within
  // it is known in the estimate (costs rise next to unknown ground). The clearance is the foot's radius
  // (3 cm), two sigmas of the cost's fall-off (4 cm) and the 1 cm that the edge-placement target allows:
  // with an edge estimated 1 cm nearer, a cell this far from the true edge costs about exp(-2) of the
  // edge's cost. (At 7 cm, one cell of placement decided whether the worst tread cell cost 17 or 29.)
  double tread_clearance_m = 0.08;
  double tread_flatness_m = 0.01;
  double edge_band_m = 0.01;         // height_rmse_off_edges_m leaves out cells this close to a true edge
};

struct TerrainMetrics {
  int observed_cells = 0;        // fused cells in range
  // Filtered height against the truth over them. The truth of a cell is the highest point of the scene
  // within it (what a foot placed there stands on; a cell straddling a step edge is the step's); the
  // RMSE against the height at the cell's centre is given too.
  double height_rmse_m = 0.0;
  double height_rmse_centre_m = 0.0;
  // The same, leaving out the cells within edge_band of a true edge: where a step edge placed within its
  // tolerance still makes a cell one step height wrong (the edge placement is judged on its own).
  double height_rmse_off_edges_m = 0.0;
  double height_bias_m = 0.0;  // mean signed error (estimate - truth) over the observed cells: drift shows here
  int off_edge_cells = 0;
  int edge_samples = 0;          // true edge crossings located in the estimate (rows and columns)
  double edge_mean_error_m = 0.0, edge_max_error_m = 0.0;
  int edge_cells = 0;            // cells on a true edge, in range
  double edge_min_cost = 100.0;  // the lowest cost among them
  double edge_cost_fraction_80 = 1.0;  // fraction of them costed at least 80
  int tread_cells = 0;           // cells on a tread, in range and known
  double tread_max_cost = 0.0;
  double tread_cost_fraction_20 = 1.0;  // fraction of them below 20
};

// truth(x, y): the true height at a point of the scene's frame. T_scene_grid: the grid's frame in the
// scene's. observed: CV_32FC1 raw fused heights (NaN = never observed); heights: filtered; cost: [0, 100].
// errors (optional): each scored cell's error against its truth (the highest point), NaN elsewhere.
TerrainMetrics evaluateTerrain(const std::function<double(double, double)>& truth, const Eigen::Isometry3d& T_scene_grid,
                               const cv::Mat& observed, const cv::Mat& heights, const cv::Mat& cost,
                               const Eigen::Vector2d& origin, double resolution_m, const Eigen::Vector2d& camera_xy_grid,
                               const TerrainMetricsConfig& config = TerrainMetricsConfig(), cv::Mat* errors = nullptr);

// The true height's range (max - min) over a disc of radius_m around a grid point: a foothold is on an
// edge when this exceeds a few centimetres.
double trueHeightRange(const std::function<double(double, double)>& truth, const Eigen::Isometry3d& T_scene_grid,
                       const Eigen::Vector2d& xy_grid, double radius_m);

}  // namespace stm
