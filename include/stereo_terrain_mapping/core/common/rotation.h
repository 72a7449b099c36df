// Small rotation helpers: roll-pitch-yaw as REP-103 uses it (fixed axes x, y, z; R = Rz(yaw) Ry(pitch) Rx(roll)).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace stm {

inline Eigen::Matrix3d rotationFromRpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

inline Eigen::Isometry3d transformFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromRpy(rpy.x(), rpy.y(), rpy.z());
  T.translation() = xyz;
  return T;
}

// The inverse of rotationFromRpy: (roll, pitch, yaw) with pitch in [-pi/2, pi/2] (URDF's and tf's rpy). At
// pitch +-pi/2 (gimbal lock) roll is 0 and yaw takes the whole rotation about z.
inline Eigen::Vector3d rpyFromRotation(const Eigen::Matrix3d& R) {
  // atan2, not asin: asin loses half the digits near +-pi/2.
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  if (std::fabs(R(2, 0)) > 1.0 - 1e-12) return Eigen::Vector3d(0.0, pitch, std::atan2(-R(0, 1), R(1, 1)));
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0)));
}

// Angle of the rotation R_a^T R_b, radians.
inline double rotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  return Eigen::AngleAxisd(R_a.transpose() * R_b).angle();
}

}  // namespace stm
