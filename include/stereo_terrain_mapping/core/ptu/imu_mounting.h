// An IMU's attitude and rates moved to the body it is mounted on: most robots mount the IMU rotated in
// base_link, and the gaze controller needs base_link's attitude and rates, not the sensor's.
#pragma once

#include <Eigen/Geometry>

namespace stm {

struct BodyImu {
  Eigen::Quaterniond q_world_base = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_base = Eigen::Vector3d::Zero();  // rad/s, in base_link
};

// q_world_base = q_world_imu R_imu_base, omega_base = R_base_imu omega_imu (the rates of a rigid body are
// the same vector in any frame fixed to it, expressed in base_link's axes).
inline BodyImu imuInBase(const Eigen::Matrix3d& R_base_imu, const Eigen::Quaterniond& q_world_imu,
                         const Eigen::Vector3d& omega_imu) {
  BodyImu out;
  out.q_world_base = Eigen::Quaterniond(q_world_imu.normalized().toRotationMatrix() * R_base_imu.transpose()).normalized();
  out.omega_base = R_base_imu * omega_imu;
  return out;
}

}  // namespace stm
