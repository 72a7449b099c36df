#include "stereo_terrain_mapping/core/fusion/odometry_estimate.h"

#include <algorithm>

namespace stm {

Matrix6d odometryPoseCovariance(const Matrix6d& icp_covariance, const OdometryCovarianceConfig& config) {
  // (rotation, translation) -> (translation, rotation): swap the 3x3 blocks.
  Matrix6d P = Matrix6d::Zero();
  P.block<3, 3>(0, 0) = icp_covariance.block<3, 3>(3, 3);
  P.block<3, 3>(3, 3) = icp_covariance.block<3, 3>(0, 0);
  P.block<3, 3>(0, 3) = icp_covariance.block<3, 3>(3, 0);
  P.block<3, 3>(3, 0) = icp_covariance.block<3, 3>(0, 3);
  P *= std::max(1.0, config.inflation);
  for (int i = 0; i < 3; ++i) {
    P(i, i) = std::max(P(i, i), config.min_position_var_m2);
    P(i + 3, i + 3) = std::max(P(i + 3, i + 3), config.min_rotation_var_rad2);
  }
  return P;
}

CameraTwist cameraTwist(const Eigen::Isometry3d& T_world_prev, const Matrix6d& pose_cov_prev,
                        const Eigen::Isometry3d& T_world_now, const Matrix6d& pose_cov_now, double dt) {
  CameraTwist twist;
  const Eigen::Isometry3d step = T_world_prev.inverse() * T_world_now;
  const Eigen::AngleAxisd aa(step.linear());
  // The step is expressed in the previous camera frame; rotate it into the current one.
  const Eigen::Matrix3d R_now_prev = step.linear().transpose();
  twist.linear = R_now_prev * step.translation() / dt;
  twist.angular = R_now_prev * (aa.axis() * aa.angle()) / dt;
  Matrix6d R = Matrix6d::Zero();
  R.block<3, 3>(0, 0) = R.block<3, 3>(3, 3) = T_world_now.linear().transpose();
  twist.covariance = R * (pose_cov_prev + pose_cov_now) * R.transpose() / (dt * dt);
  return twist;
}

}  // namespace stm
