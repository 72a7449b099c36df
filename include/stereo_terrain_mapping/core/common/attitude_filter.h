// Attitude from a bare IMU's gyro and accelerometer, for IMUs that give no orientation (REP-145:
// orientation_covariance[0] = -1; EuRoC's ADIS16448 and most MEMS parts): a complementary filter (Mahony,
// Hamel and Pflimlin, IEEE TAC 2008, without the bias estimate). The gyro's rates are integrated; the
// accelerometer's direction pulls roll and pitch towards gravity's reaction with time constant tau_s, only
// while its norm is within accel_gate_m_s2 of g (a body whose specific force is gravity's: still, or moving
// steadily; a trot's footfalls are gated out or averaged by the slow gain). Yaw is the gyro's alone and
// drifts with its bias: the PTU's gaze uses it over seconds, not as a heading.
//
// Accuracy of roll and pitch: the accelerometer's bias over g (0.1 m/s^2 is 0.6 deg), plus the gyro's bias
// times tau_s (0.01 deg/s over 2 s: 0.02 deg), plus what the body's own acceleration tilts the specific force
// by, averaged over tau_s (test_attitude_filter: 0.09 deg rms, 0.16 deg at worst on a trotting body).
#pragma once

#include <limits>

#include <Eigen/Geometry>

namespace stm {

struct AttitudeFilterConfig {
  double tau_s = 2.0;             // time constant of the accelerometer's pull on roll and pitch
  double accel_gate_m_s2 = 1.5;   // samples whose norm is further from g correct nothing
  double max_dt_s = 0.1;          // a longer gap between samples (a dropped stream) restarts from the next one
};

class AttitudeFilter {
 public:
  explicit AttitudeFilter(const AttitudeFilterConfig& config = AttitudeFilterConfig()) : config_(config) {}

  // One IMU sample at t (seconds): rates (rad/s) and specific force (m/s^2), both in the sensor frame. The
  // first usable sample (or the first after a gap) sets roll and pitch from the accelerometer alone, yaw 0.
  // Non-finite samples and time going back are ignored and return false.
  bool update(double t, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel);

  bool initialised() const { return initialised_; }
  void reset() { initialised_ = false; }
  // q_world_sensor: world z up, yaw from wherever the filter started.
  Eigen::Quaterniond orientation() const { return q_; }

 private:
  AttitudeFilterConfig config_;
  bool initialised_ = false;
  double t_ = std::numeric_limits<double>::quiet_NaN();
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
};

}  // namespace stm
