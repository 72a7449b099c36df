// The pan/tilt stereo head's kinematic chain, REP-105 frame names in the comments:
// base_link -> ptu_base_link (static, calibration) -> ptu_pan_link (pan about z) -> ptu_tilt_link (tilt about
// y, positive tilts the camera down) -> camera_link (static, calibration) -> camera_{left,right}_optical_frame.
// T_A_B maps B's coordinates into A's, A and B being those tf frames without "_link" or "_frame": base,
// ptu_base, ptu_pan, ptu_tilt, camera, left_optical, right_optical.
#pragma once

#include <Eigen/Geometry>

#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {

struct CameraHeadConfig {
  // Defaults match config/calibration.yaml.
  Eigen::Isometry3d T_base_ptu_base = transformFromXyzRpy({0.40, 0.0, 0.30}, {0.0, 0.0, 0.0});
  Eigen::Vector3d pan_to_tilt_m{0.0, 0.0, 0.05};  // offset of the tilt axis above the pan link's origin
  // The camera is mounted pitched down 30 deg on the tilt bracket, so the PTU's nominal 25 deg tilt gives
  // the paper's 55 deg and leaves tilt range for compensation in both directions.
  Eigen::Isometry3d T_ptu_tilt_camera = transformFromXyzRpy({0.05, 0.0, 0.10}, {0.0, 0.5235987755982988, 0.0});
  Eigen::Isometry3d T_camera_left_optical =
      transformFromXyzRpy({0.0, 0.06, 0.0}, {-1.5707963267948966, 0.0, -1.5707963267948966});
  Eigen::Isometry3d T_camera_right_optical =
      transformFromXyzRpy({0.0, -0.06, 0.0}, {-1.5707963267948966, 0.0, -1.5707963267948966});
};

class CameraHead {
 public:
  explicit CameraHead(const CameraHeadConfig& config = CameraHeadConfig()) : config_(config) {}
  const CameraHeadConfig& config() const { return config_; }

  Eigen::Isometry3d T_ptu_base_ptu_pan(double pan_rad) const;
  Eigen::Isometry3d T_ptu_pan_ptu_tilt(double tilt_rad) const;
  // base_link -> camera_left_optical_frame for the given joint angles.
  Eigen::Isometry3d T_base_left_optical(double pan_rad, double tilt_rad) const;
  Eigen::Isometry3d T_base_right_optical(double pan_rad, double tilt_rad) const;
  // The stereo baseline implied by the two optical frames, metres.
  double baselineM() const;

 private:
  CameraHeadConfig config_;
};

}  // namespace stm
