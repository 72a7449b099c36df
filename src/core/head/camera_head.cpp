#include "stereo_terrain_mapping/core/head/camera_head.h"

namespace stm {

Eigen::Isometry3d CameraHead::T_ptubase_pan(double pan_rad) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(pan_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

Eigen::Isometry3d CameraHead::T_pan_tilt(double tilt_rad) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = config_.pan_to_tilt_m;
  return T;
}

Eigen::Isometry3d CameraHead::T_base_left(double pan_rad, double tilt_rad) const {
  return config_.T_base_ptubase * T_ptubase_pan(pan_rad) * T_pan_tilt(tilt_rad) * config_.T_tilt_cameralink *
         config_.T_cameralink_left;
}

Eigen::Isometry3d CameraHead::T_base_right(double pan_rad, double tilt_rad) const {
  return config_.T_base_ptubase * T_ptubase_pan(pan_rad) * T_pan_tilt(tilt_rad) * config_.T_tilt_cameralink *
         config_.T_cameralink_right;
}

double CameraHead::baselineM() const {
  return (config_.T_cameralink_left.inverse() * config_.T_cameralink_right).translation().norm();
}

}  // namespace stm
