#include "stereo_terrain_mapping/core/terrain/foothold_selection.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace stm {

const char* legName(int leg) {
  static const char* const kNames[4] = {"LF", "RF", "LH", "RH"};
  return leg >= 0 && leg < 4 ? kNames[leg] : "?";
}

double headingOf(const Eigen::Isometry3d& T_grid_base) {
  const Eigen::Vector3d x = T_grid_base.linear().col(0);
  return std::atan2(x.y(), x.x());
}

std::array<Foothold, 4> selectFootholds(const cv::Mat& heights, const cv::Mat& cost, const Eigen::Vector2d& origin,
                                        double resolution_m, const Eigen::Isometry3d& T_grid_base,
                                        double step_length_m, const LegConfig& legs, double max_cost) {
  CV_Assert(heights.type() == CV_32FC1 && cost.type() == CV_32FC1 && heights.size() == cost.size());
  std::array<Foothold, 4> result;
  const double yaw = headingOf(T_grid_base);
  const Eigen::Vector2d heading(std::cos(yaw), std::sin(yaw));
  const double min_leg = legs.nominal_leg_m - legs.max_retraction_m, max_leg = legs.nominal_leg_m + legs.max_extension_m;
  const int r = static_cast<int>(std::ceil(legs.search_radius_m / resolution_m));
  for (int leg = 0; leg < 4; ++leg) {
    Foothold& f = result[leg];
    const Eigen::Vector3d hip = T_grid_base * Eigen::Vector3d(legs.hips_base[leg].x(), legs.hips_base[leg].y(),
                                                              legs.hip_height_m);
    f.nominal = hip.head<2>() + step_length_m * heading;
    const int cx = static_cast<int>(std::floor((f.nominal.x() - origin.x()) / resolution_m));
    const int cy = static_cast<int>(std::floor((f.nominal.y() - origin.y()) / resolution_m));
    double best = std::numeric_limits<double>::infinity();
    for (int iy = std::max(0, cy - r); iy <= std::min(heights.rows - 1, cy + r); ++iy) {
      const float* h = heights.ptr<float>(iy);
      const float* c = cost.ptr<float>(iy);
      const double y = origin.y() + (iy + 0.5) * resolution_m;
      for (int ix = std::max(0, cx - r); ix <= std::min(heights.cols - 1, cx + r); ++ix) {
        if (std::isnan(h[ix]) || !(c[ix] < max_cost)) continue;
        const double x = origin.x() + (ix + 0.5) * resolution_m;
        const double d = std::hypot(x - f.nominal.x(), y - f.nominal.y());
        if (d > legs.search_radius_m) continue;
        const double leg_length = (Eigen::Vector3d(x, y, h[ix]) - hip).norm();
        if (leg_length < min_leg || leg_length > max_leg) continue;
        const double score = c[ix] + legs.distance_weight * d;
        if (score < best) {
          best = score;
          f.found = true;
          f.position = Eigen::Vector3d(x, y, h[ix]);
          f.cost = c[ix];
          f.score = score;
        }
      }
    }
  }
  return result;
}

}  // namespace stm
