// A trotting quadruped's body motion over a terrain: forward walk with roll, pitch, heave and a little yaw
// oscillating at the gait frequency, the body riding at a fixed height over the smoothed ground.
#pragma once

#include <vector>

#include <Eigen/Geometry>

#include "stereo_terrain_mapping/core/common/rotation.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"

namespace stm {

struct TrotConfig {
  double step_length_m = 0.10;   // forward progress per step (the paper: about 10 cm)
  double step_frequency_hz = 2.0;  // steps per second; a trot's gait cycle is two steps
  double body_height_m = 0.55;   // base_link above the smoothed ground
  double roll_amplitude_rad = 0.035;   // 2 deg, at the gait (cycle) frequency
  double pitch_amplitude_rad = 0.026;  // 1.5 deg, at the step frequency
  double yaw_amplitude_rad = 0.009;    // 0.5 deg, at the gait frequency
  double heave_amplitude_m = 0.012;    // at the step frequency
  double ground_smoothing_m = 0.20;    // Gaussian sigma of the ground profile the body follows
  // PTU head: nominal joint angles and the fraction of body pitch and yaw it cancels (0 = head fixed).
  double pan_nominal_rad = 0.0;
  double tilt_nominal_rad = 0.4363323129985824;  // 25 deg; with the 30 deg mount pitch the camera looks 55 deg down
  double ptu_compensation = 0.0;
};

struct BodyState {
  Eigen::Isometry3d T_map_base = Eigen::Isometry3d::Identity();
  Eigen::Vector3d omega_base = Eigen::Vector3d::Zero();          // angular velocity in base_link, rad/s
  Eigen::Vector3d specific_force_base = Eigen::Vector3d::Zero();  // accelerometer reading (gravity included)
};

class TrotMotion {
 public:
  TrotMotion(const TrotConfig& config, const TerrainScene& scene);

  const TrotConfig& config() const { return config_; }
  Eigen::Isometry3d T_map_base(double t) const;
  // Pose, angular velocity and specific force from central differences of T_map_base.
  BodyState state(double t) const;
  // PTU joint angles at time t, radians.
  void ptuJoints(double t, double* pan_rad, double* tilt_rad) const;

 private:
  double ground(double x) const;       // smoothed ground height, a C2 cubic B-spline
  double groundSlope(double x) const;  // its derivative
  void rpy(double t, double* roll, double* pitch, double* yaw) const;

  TrotConfig config_;
  double profile_x0_ = 0.0;
  double profile_dx_ = 0.01;
  std::vector<double> profile_;  // B-spline control points of the ground profile along y = 0
};

}  // namespace stm
