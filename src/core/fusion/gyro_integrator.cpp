#include "stereo_terrain_mapping/core/fusion/gyro_integrator.h"

#include <algorithm>

namespace stm {

namespace {
Eigen::Quaterniond exp(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, w / a));
}
}  // namespace

bool GyroIntegrator::add(double t, const Eigen::Vector3d& omega) {
  if (!std::isfinite(t) || !omega.allFinite() || (!samples_.empty() && t <= samples_.back().t)) return false;
  samples_.push_back({t, omega});
  while (samples_.size() > 2 && samples_.front().t < t - history_s_) samples_.pop_front();
  return true;
}

void GyroIntegrator::clearBefore(double t) {
  while (samples_.size() > 1 && samples_[1].t <= t) samples_.pop_front();
}

bool GyroIntegrator::rotationBetween(double t0, double t1, Eigen::Quaterniond* rotation, double max_gap_s) const {
  if (samples_.empty() || t1 < t0) return false;
  if (samples_.front().t > t0 + max_gap_s || samples_.back().t < t1 - max_gap_s) return false;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  // First sample at or before t0 (or the first one, if t0 precedes them within the gap).
  auto it = std::upper_bound(samples_.begin(), samples_.end(), t0, [](double t, const Sample& s) { return t < s.t; });
  if (it != samples_.begin()) --it;
  for (; it != samples_.end() && it->t < t1; ++it) {
    const double a = std::max(t0, it->t);
    const double b = std::next(it) == samples_.end() ? t1 : std::min(t1, std::next(it)->t);
    if (b > a) q = q * exp(it->omega * (b - a));
  }
  *rotation = q.normalized();
  return true;
}

}  // namespace stm
