#include "stereo_terrain_mapping/core/common/imu_attitude_buffer.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "stereo_terrain_mapping/core/common/gravity_levelling.h"

namespace stm {

void ImuAttitudeBuffer::addOrientation(double t, const Eigen::Quaterniond& q_world_imu) {
  seen_ = true;
  orientations_.emplace_back(t, q_world_imu.normalized());
  while (orientations_.size() > 1 && orientations_.back().first - orientations_.front().first > keep_s_)
    orientations_.pop_front();
}

void ImuAttitudeBuffer::addAcceleration(double t, const Eigen::Vector3d& a_imu) {
  seen_ = true;
  if (!a_imu.allFinite()) return;
  accelerations_.emplace_back(t, a_imu);
  while (accelerations_.size() > 1 && accelerations_.back().first - accelerations_.front().first > keep_s_)
    accelerations_.pop_front();
}

void ImuAttitudeBuffer::clear() {
  seen_ = false;
  orientations_.clear();
  accelerations_.clear();
}

ImuAttitude ImuAttitudeBuffer::attitudeAt(double t, double window_s) const {
  if (window_s < 0.0) window_s = gravity_window_s_;
  ImuAttitude out;
  const std::pair<double, Eigen::Quaterniond>* best = nullptr;
  for (const auto& o : orientations_)
    if (std::fabs(o.first - t) < orientation_gap_s_ && (!best || std::fabs(o.first - t) < std::fabs(best->first - t)))
      best = &o;
  if (best) {
    out.ok = true;
    out.R_world_imu = best->second.toRotationMatrix();
    out.source = "IMU orientation";
    return out;
  }
  if (accelerations_.empty()) {
    out.wait = seen_;
    return out;
  }
  std::vector<Eigen::Vector3d> window;
  double first = 0.0, last = 0.0;
  for (const auto& a : accelerations_)
    if (a.first > t - window_s && a.first <= t + 0.005) {
      if (window.empty()) first = a.first;
      last = a.first;
      window.push_back(a.second);
    }
  const GravityEstimate g = estimateGravity(window);
  if (!g.ok) {
    out.wait = accelerations_.back().first < t + window_s;  // later samples may settle it
    return out;
  }
  out.ok = true;
  out.window_s = last - first;
  out.R_world_imu = levelRotation(g);
  std::ostringstream what;
  what << "accelerometer (" << g.samples << " samples, spread " << g.spread_m_s2 << " m/s^2)";
  out.source = what.str();
  return out;
}

Eigen::Matrix3d levellingRotation(const Eigen::Matrix3d& R_world_anchor) {
  const double yaw = std::atan2(R_world_anchor(1, 0), R_world_anchor(0, 0));
  return Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_world_anchor;
}

Eigen::Vector2d levelledRollPitchDeg(const Eigen::Matrix3d& L) {
  return Eigen::Vector2d(std::atan2(L(2, 1), L(2, 2)), -std::asin(std::max(-1.0, std::min(1.0, L(2, 0))))) *
         (180.0 / M_PI);
}

}  // namespace stm
