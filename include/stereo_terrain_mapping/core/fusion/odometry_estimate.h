// The mapping's pose and velocity as nav_msgs/Odometry carries them, with covariances a consumer
// (robot_localization, a planner) can trust: the pose's from ICP's information, the twist's propagated from
// the two poses it is differenced from. ROS-free; the nodelet copies the matrices into the message.
#pragma once

#include <Eigen/Geometry>

namespace stm {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct OdometryCovarianceConfig {
  // ICP's covariance assumes independent pixel residuals; neighbouring pixels share the matcher's window
  // and the model's smoothing, so it is optimistic by about the number of pixels per independent patch.
  // Measured (test_odometry_estimate, the stairs walk): the frame-to-frame errors' NEES was 18x its
  // expected value uninflated; x50 puts it at 0.4x, on the safe side for noisier real stereo.
  double inflation = 50.0;
  double min_position_var_m2 = 1e-8;    // (0.1 mm)^2: a floor, so that no direction ever claims certainty
  double min_rotation_var_rad2 = 1e-8;  // (0.1 mrad)^2
};

// ICP's covariance (rotation, translation; IcpResult::covariance) to nav_msgs/Odometry's pose covariance
// (x, y, z, rotation about x, y, z; same world frame), inflated and floored.
Matrix6d odometryPoseCovariance(const Matrix6d& icp_covariance, const OdometryCovarianceConfig& config);

struct CameraTwist {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // m/s, in the camera's own frame at T_now
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // rad/s, idem
  Matrix6d covariance = Matrix6d::Zero();             // (linear, angular), the same frame
};

// The velocity of the step from T_world_prev to T_world_now over dt seconds, in the camera's frame
// (nav_msgs/Odometry's twist is in child_frame_id). Its covariance is first-order: the two poses'
// covariances (odometryPoseCovariance's order, world axes) rotated into the camera, summed (independent
// errors) and divided by dt^2. dt must be positive.
CameraTwist cameraTwist(const Eigen::Isometry3d& T_world_prev, const Matrix6d& pose_cov_prev,
                        const Eigen::Isometry3d& T_world_now, const Matrix6d& pose_cov_now, double dt);

}  // namespace stm
