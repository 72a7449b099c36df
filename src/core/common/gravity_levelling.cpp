#include "stereo_terrain_mapping/core/common/gravity_levelling.h"

#include <cmath>

namespace stm {

GravityEstimate estimateGravity(const std::vector<Eigen::Vector3d>& a, size_t min_samples, double max_norm_error_m_s2,
                                double max_spread_m_s2) {
  GravityEstimate g;
  g.samples = a.size();
  if (a.size() < min_samples || a.empty()) return g;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double norm_sum = 0.0, norm_sq = 0.0;
  for (const Eigen::Vector3d& s : a) {
    if (!s.allFinite()) return g;
    mean += s;
    norm_sum += s.norm();
    norm_sq += s.squaredNorm();
  }
  mean /= static_cast<double>(a.size());
  const double n = static_cast<double>(a.size());
  const double norm_mean = norm_sum / n;
  g.spread_m_s2 = std::sqrt(std::max(0.0, norm_sq / n - norm_mean * norm_mean));
  g.norm_m_s2 = mean.norm();
  if (!(g.norm_m_s2 > 0.0) || std::fabs(g.norm_m_s2 - 9.81) > max_norm_error_m_s2 || g.spread_m_s2 > max_spread_m_s2)
    return g;
  g.up_sensor = mean / g.norm_m_s2;
  g.ok = true;
  return g;
}

Eigen::Matrix3d levelRotation(const GravityEstimate& gravity) {
  return Eigen::Quaterniond::FromTwoVectors(gravity.up_sensor, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace stm
