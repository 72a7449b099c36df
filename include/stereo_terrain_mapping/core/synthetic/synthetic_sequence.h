// The synthetic terrain sequence: a scene, a trotting body, the pan/tilt head and the stereo renderer tied
// to one clock, with every stream the robot would record (images, IMU, joint states) and ground truth.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "stereo_terrain_mapping/core/head/camera_head.h"
#include "stereo_terrain_mapping/core/synthetic/stereo_renderer.h"
#include "stereo_terrain_mapping/core/synthetic/terrain_scene.h"
#include "stereo_terrain_mapping/core/synthetic/trot_motion.h"

namespace stm {

struct SequenceConfig {
  SceneConfig scene;
  TrotConfig trot;
  CameraHeadConfig head;
  RendererConfig renderer;
  int num_frames = 300;
  double camera_rate_hz = 15.0;
  double imu_rate_hz = 200.0;
  double joint_rate_hz = 50.0;
  double gyro_noise_rad_s = 0.002;  // white noise per sample
  double accel_noise_m_s2 = 0.02;
  double start_time_s = 1000.0;  // sequence clock at frame 0 (bag time; deterministic)
};

struct ImuSample {
  double t = 0.0;
  Eigen::Quaterniond orientation_map_base = Eigen::Quaterniond::Identity();  // a perfect attitude filter
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // base_link, rad/s
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();  // base_link, m/s^2, gravity included
};

struct JointSample {
  double t = 0.0;
  double pan_rad = 0.0;
  double tilt_rad = 0.0;
};

class SyntheticSequence {
 public:
  explicit SyntheticSequence(const SequenceConfig& config);

  const SequenceConfig& config() const { return config_; }
  const TerrainScene& scene() const { return scene_; }
  const TrotMotion& motion() const { return motion_; }
  const CameraHead& head() const { return head_; }
  const StereoRenderer& renderer() const { return renderer_; }
  StereoCamera stereoCamera() const { return {config_.renderer.camera, head_.baselineM()}; }

  // Time of frame k on the sequence clock; motion time is measured from start_time_s.
  double frameTime(int k) const { return config_.start_time_s + k / config_.camera_rate_hz; }
  Eigen::Isometry3d T_map_base(double t) const { return motion_.T_map_base(t - config_.start_time_s); }
  Eigen::Isometry3d T_map_left(double t) const;
  Eigen::Isometry3d T_map_right(double t) const;
  StereoFrame renderFrame(int k) const;

  // All IMU and joint samples from frame 0's time to the last frame's, with seeded noise.
  std::vector<ImuSample> imuSamples() const;
  std::vector<JointSample> jointSamples() const;
  double duration() const { return (config_.num_frames - 1) / config_.camera_rate_hz; }

 private:
  SequenceConfig config_;
  TerrainScene scene_;
  TrotMotion motion_;
  CameraHead head_;
  StereoRenderer renderer_;
};

}  // namespace stm
