#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"

#include <cmath>
#include <random>

namespace stm {

SyntheticSequence::SyntheticSequence(const SequenceConfig& config)
    : config_(config),
      scene_(config.scene),
      motion_(config.trot, scene_),
      head_(config.head),
      renderer_(scene_, config.renderer) {}

Eigen::Isometry3d SyntheticSequence::T_map_left(double t) const {
  double pan, tilt;
  motion_.ptuJoints(t - config_.start_time_s, &pan, &tilt);
  return T_map_base(t) * head_.T_base_left_optical(pan, tilt);
}

Eigen::Isometry3d SyntheticSequence::T_map_right(double t) const {
  double pan, tilt;
  motion_.ptuJoints(t - config_.start_time_s, &pan, &tilt);
  return T_map_base(t) * head_.T_base_right_optical(pan, tilt);
}

StereoFrame SyntheticSequence::renderFrame(int k) const {
  const double t = frameTime(k);
  return renderer_.render(T_map_left(t), T_map_right(t), static_cast<uint64_t>(k));
}

std::vector<ImuSample> SyntheticSequence::imuSamples() const {
  std::mt19937 rng(config_.scene.seed * 31U + 7U);
  std::normal_distribution<double> gyro(0.0, config_.gyro_noise_rad_s), accel(0.0, config_.accel_noise_m_s2);
  const int n = static_cast<int>(std::floor(duration() * config_.imu_rate_hz)) + 1;
  std::vector<ImuSample> out(n);
  for (int i = 0; i < n; ++i) {
    const double t_rel = i / config_.imu_rate_hz;
    const BodyState s = motion_.state(t_rel);
    ImuSample& m = out[i];
    m.t = config_.start_time_s + t_rel;
    m.orientation_map_base = Eigen::Quaterniond(s.T_map_base.linear());
    m.angular_velocity = s.omega_base + Eigen::Vector3d(gyro(rng), gyro(rng), gyro(rng));
    m.linear_acceleration = s.specific_force_base + Eigen::Vector3d(accel(rng), accel(rng), accel(rng));
  }
  return out;
}

std::vector<JointSample> SyntheticSequence::jointSamples() const {
  const int n = static_cast<int>(std::floor(duration() * config_.joint_rate_hz)) + 1;
  std::vector<JointSample> out(n);
  for (int i = 0; i < n; ++i) {
    const double t_rel = i / config_.joint_rate_hz;
    out[i].t = config_.start_time_s + t_rel;
    motion_.ptuJoints(t_rel, &out[i].pan_rad, &out[i].tilt_rad);
  }
  return out;
}

}  // namespace stm
