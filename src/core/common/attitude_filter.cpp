#include "stereo_terrain_mapping/core/common/attitude_filter.h"

#include <cmath>

namespace stm {

namespace {
constexpr double kGravity = 9.80665;

// The rotation taking the sensor's measured up onto world z, yaw zero: R_world_sensor.
Eigen::Quaterniond levelFrom(const Eigen::Vector3d& accel) {
  return Eigen::Quaterniond::FromTwoVectors(accel.normalized(), Eigen::Vector3d::UnitZ());
}
}  // namespace

bool AttitudeFilter::update(double t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel) {
  if (!std::isfinite(t) || !gyro.allFinite() || !accel.allFinite()) return false;
  const double norm = accel.norm();
  const bool gravity_like = std::fabs(norm - kGravity) < config_.accel_gate_m_s2;
  const double dt = t - t_;
  if (initialised_ && !(dt >= 0.0)) return false;  // time went back, or the same stamp twice
  if (!initialised_ || dt > config_.max_dt_s) {
    t_ = t;
    initialised_ = gravity_like;
    if (gravity_like) q_ = levelFrom(accel);
    return gravity_like;
  }
  t_ = t;
  // The correction: the angle between the measured up and the up the attitude predicts, in the sensor frame,
  // turned into a rate that closes it in tau_s.
  Eigen::Vector3d omega = gyro;
  if (gravity_like) {
    const Eigen::Vector3d up_predicted = q_.conjugate() * Eigen::Vector3d::UnitZ();
    omega += (accel / norm).cross(up_predicted) * (1.0 / config_.tau_s);
  }
  const double angle = omega.norm() * dt;
  if (angle > 1e-12) q_ = (q_ * Eigen::Quaterniond(Eigen::AngleAxisd(angle, omega.normalized()))).normalized();
  return true;
}

}  // namespace stm
