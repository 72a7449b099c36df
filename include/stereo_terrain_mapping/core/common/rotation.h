// Small rotation helpers: roll-pitch-yaw as REP-103 uses it (fixed axes x, y, z; R = Rz(yaw) Ry(pitch) Rx(roll)).
#pragma once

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

// Angle of the rotation R_a^T R_b, radians.
inline double rotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  return Eigen::AngleAxisd(R_a.transpose() * R_b).angle();
}

}  // namespace stm
