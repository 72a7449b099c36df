// The foothold cost map of the paper (section V-C), from a filtered height map (CV_32FC1, NaN unknown):
//   1. edges: the height gradient's magnitude, weighted by its direction relative to the robot's heading
//      (a riser across the path and a side slope need not cost the same), mapped to [0, 100] between a
//      free slope and a forbidden one;
//   2. a morphological dilation by the foot's radius: a foot centred near an edge touches it;
//   3. a Gaussian fall-off beyond that: the cost decreases with the distance from the dilated edges;
// then combined linearly with |h - ground level| (the robot's stance height). Unknown cells cost the most.
// Costs are floats in [0, 100]; the buffers are the caller's and are reused from frame to frame.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace stm {

struct CostMapConfig {
  // With differences over +-1 cm: a 1 cm seam between two views costs nothing, a 3 cm step costs 100 (a
  // 12 cm riser reads as 6). Ramps below 27 deg are free.
  double free_slope = 0.5;        // rise over run below which a gradient costs nothing
  // Half the baseline of the height differences, metres (rounded to whole cells, at least one): over one
  // 5 mm cell, 2 mm of noise reads as a 0.4 slope; over 1 cm, as 0.2. A step stays far above max_slope.
  double gradient_step_m = 0.01;
  double max_slope = 1.5;         // rise over run at which the edge cost reaches 100
  double along_weight = 1.0;      // weight of the gradient along the robot's heading
  double across_weight = 1.0;     // weight of the gradient across it
  double foot_radius_m = 0.03;    // dilation radius: the paper's foot
  double falloff_sigma_m = 0.02;  // Gaussian fall-off of the edge cost beyond the foot radius
  double edge_weight = 1.0;       // factor of the edge term in the sum
  double height_weight = 20.0;    // cost per metre of |h - ground level|
  double unknown_cost = 100.0;    // unknown cells (the paper: the maximum)
  // A known cell next to an unknown one is a frontier: behind it may be a drop that the camera could not
  // see (the ground behind a stone or beside a flight of stairs is occluded). It enters the edge image
  // with this cost, so a foot is not placed within its radius of unseen ground. 0 = not at all.
  double frontier_cost = 100.0;
  // Dilate and blur at half resolution (within one cell of the full-resolution result, on the safe side;
  // a quarter of the work).
  bool coarse_spread = true;
};

// Repairs values out of range (negative radii, max_slope <= free_slope) instead of failing.
CostMapConfig repairCostMapConfig(CostMapConfig c);

// Scratch images reused between calls (sized on first use).
struct CostMapBuffers {
  cv::Mat edge, coarse, dilated, blurred, kernel;
  int kernel_radius = -1;
};

// heading_rad: the robot's yaw in the grid's frame (x along columns, y along rows). ground_level_m: the
// height the robot stands on. cost: CV_32FC1 of heights' size, in [0, 100].
void computeCostMap(const cv::Mat& heights, double resolution_m, double heading_rad, double ground_level_m,
                    const CostMapConfig& config, CostMapBuffers* buffers, cv::Mat* cost);

// The edge term alone (step 1), for tests: CV_32FC1 in [0, 100], 0 where the gradient is unknown.
void edgeCost(const cv::Mat& heights, double resolution_m, double heading_rad, const CostMapConfig& config,
              cv::Mat* edge);

// nav_msgs/OccupancyGrid's convention, as costmap_2d and rviz read it: 0-100 (rounded, clamped) on cells
// with a height, -1 on unknown ones (NaN height). The float cost image keeps the planner's view instead:
// an unknown cell costs unknown_cost there. out: row-major, heights' size.
void occupancyFromCost(const cv::Mat& cost, const cv::Mat& heights, std::vector<int8_t>* out);

}  // namespace stm
