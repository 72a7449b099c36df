// Foothold selection on the cost map: for each leg, the cheapest reachable cell near where a step of the
// given length puts the foot nominally (the paper's section V-C: a penalty for the distance to the nominal
// leg position, 0.56 m, reachable between 10 cm extension and 20 cm retraction).
#pragma once

#include <array>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

namespace stm {

struct LegConfig {
  // Hip positions in base_link (x forward, y left), metres: HyQ's, in the order LF, RF, LH, RH.
  std::array<Eigen::Vector2d, 4> hips_base{{Eigen::Vector2d(0.3735, 0.207), Eigen::Vector2d(0.3735, -0.207),
                                            Eigen::Vector2d(-0.3735, 0.207), Eigen::Vector2d(-0.3735, -0.207)}};
  double hip_height_m = 0.0;         // hips' height in base_link
  double nominal_leg_m = 0.56;       // hip-to-foot distance at the nominal foothold
  double max_extension_m = 0.10;     // longest leg: nominal + this
  double max_retraction_m = 0.20;    // shortest leg: nominal - this
  double search_radius_m = 0.15;     // candidate cells within this of the nominal foothold (horizontally)
  double distance_weight = 100.0;    // cost per metre from the nominal foothold
};

const char* legName(int leg);  // "LF", "RF", "LH", "RH"

struct Foothold {
  bool found = false;   // false: no known, reachable cell within the search radius
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // in the grid's frame (cell centre, its height)
  double cost = 100.0;      // the cost map's value there, [0, 100]
  double score = 0.0;       // cost + distance penalty: what was minimised
  Eigen::Vector2d nominal = Eigen::Vector2d::Zero();  // the nominal foothold, grid frame
};

// The grid: cell (row iy, column ix) is centred at origin + ((ix + 0.5) res, (iy + 0.5) res). T_grid_base:
// base_link in the grid's frame (z up); the step goes along its heading. Unknown cells (NaN height) and
// cells at or above max_cost are never chosen.
std::array<Foothold, 4> selectFootholds(const cv::Mat& heights, const cv::Mat& cost, const Eigen::Vector2d& origin,
                                        double resolution_m, const Eigen::Isometry3d& T_grid_base,
                                        double step_length_m, const LegConfig& legs, double max_cost = 100.0);

// Heading (yaw) of a pose's x axis in the grid's x-y plane, radians.
double headingOf(const Eigen::Isometry3d& T_grid_base);

}  // namespace stm
