#include "stereo_terrain_mapping/core/head/camera_head.h"

namespace stm {

Eigen::Isometry3d CameraHead::T_ptu_base_ptu_pan(double pan_rad) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(pan_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return T;
}

Eigen::Isometry3d CameraHead::T_ptu_pan_ptu_tilt(double tilt_rad) const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T.translation() = config_.pan_to_tilt_m;
  return T;
}

Eigen::Isometry3d CameraHead::T_base_left_optical(double pan_rad, double tilt_rad) const {
  return config_.T_base_ptu_base * T_ptu_base_ptu_pan(pan_rad) * T_ptu_pan_ptu_tilt(tilt_rad) *
         config_.T_ptu_tilt_camera * config_.T_camera_left_optical;
}

Eigen::Isometry3d CameraHead::T_base_right_optical(double pan_rad, double tilt_rad) const {
  return config_.T_base_ptu_base * T_ptu_base_ptu_pan(pan_rad) * T_ptu_pan_ptu_tilt(tilt_rad) *
         config_.T_ptu_tilt_camera * config_.T_camera_right_optical;
}

double CameraHead::baselineM() const {
  return (config_.T_camera_left_optical.inverse() * config_.T_camera_right_optical).translation().norm();
}

}  // namespace stm
