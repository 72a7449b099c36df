// What the mapping knows of the camera's motion since its previous frame, before ICP: the robot's own
// estimates (the gyro's rotation, the odom frame's motion from leg odometry or a state estimator) and a
// constant-velocity model of the poses ICP accepted. Together they give ICP its initial guesses, so that
// tracking survives the frames an overloaded computer skips (at a stride of 4 and 15 Hz the camera moves
// about 7 cm and several degrees between two frames taken).
#pragma once

#include <cmath>
#include <deque>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

namespace stm {

struct MotionPrior {
  // The frame's time, seconds on any clock the caller keeps steady; NaN: unknown (no constant-velocity
  // prediction for this frame, and it does not feed the model).
  double stamp_s = std::numeric_limits<double>::quiet_NaN();
  // The camera's rotation since the previous frame processed, R_prev^T R_now (from the gyro), and the
  // displacement of the camera's centre that goes with it (in the previous camera frame) when the body turns
  // about its IMU and the head's joints move as tf has them: the camera sits far from the IMU on a head, so
  // a 2 deg roll alone moves it sideways by a centimetre or more (see cameraMotionFromGyro).
  bool has_rotation = false;
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d rotation_translation = Eigen::Vector3d::Zero();
  // The camera's whole motion since the previous frame processed, T_prev_now (from the odom frame in tf).
  bool has_motion = false;
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
};

// The camera's velocity from the accepted poses of the last window_s seconds, extrapolated to a later
// time. It is a guess for ICP, checked by ICP's own tests (inliers, conditioning, the jump from the guess),
// never a pose by itself. The window: a legged body surges and heaves at its step frequency (1.5-3 Hz),
// so the last step alone extrapolates that oscillation; over about half a second it averages out and the
// walking speed remains. At a stride of 4 on the synthetic trot the last step alone is 40 mm off every
// other frame.
class ConstantVelocityModel {
 public:
  // Poses further apart than max_gap_s (or a prediction further ahead than that) are not extrapolated:
  // over a long gap a legged robot's motion is anything but constant.
  explicit ConstantVelocityModel(double max_gap_s = 0.5, double window_s = 0.55)
      : max_gap_s_(max_gap_s), window_s_(window_s) {}

  void setMaxGap(double max_gap_s) { max_gap_s_ = max_gap_s; }
  void setWindow(double window_s) { window_s_ = window_s; }
  // A pose ICP accepted at time t (seconds). A non-finite t, or one not after the last, clears the model
  // first; so does a gap over max_gap_s.
  void addPose(double t, const Eigen::Isometry3d& T_world_camera);
  void clear() { poses_.clear(); }

  // The pose at time t: the last pose moved on by the window's mean velocity for (t - t_last). False when
  // the model has fewer than two poses or t is not after the last pose or more than max_gap_s ahead.
  bool predict(double t, Eigen::Isometry3d* T_world_camera) const;

 private:
  double max_gap_s_, window_s_;
  std::deque<std::pair<double, Eigen::Isometry3d>> poses_;  // oldest first, within window_s of the last
};

// T^s on SE(3) (the screw motion of T scaled by s): exact for any real s, T^1 = T, T^2 = T * T.
Eigen::Isometry3d scaleMotion(const Eigen::Isometry3d& T, double s);

// The camera's motion between two frames when the body only turned, by the gyro's rotation dR_imu (the IMU
// frame at the first to the IMU frame at the second, integrated) about the IMU's origin, while the head's
// joints moved the camera on the body as T_imu_camera at both stamps says (from tf):
// T_ic(prev)^-1 [dR_imu, 0] T_ic(now). Its rotation is R_ic(prev)^T dR_imu R_ic(now); its translation is
// where the lever arm from the IMU to the camera, and the PTU, carry the camera's centre. The body's own
// translation is not in it (the gyro cannot see it).
Eigen::Isometry3d cameraMotionFromGyro(const Eigen::Isometry3d& T_imu_camera_prev, const Eigen::Quaterniond& dR_imu,
                                       const Eigen::Isometry3d& T_imu_camera_now);

// A MotionPrior's rotation from such a motion.
void setGyroMotion(const Eigen::Isometry3d& camera_motion, MotionPrior* prior);

// A candidate initial pose for ICP and where it came from (for diagnostics).
struct PoseGuess {
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();
  std::string source;  // "odom", "constant velocity", "gyro", "held"
};

// ICP's initial guesses for a frame, in the order they are tried: the odom motion, the gyro's rotation
// (with the displacement it gives the camera; the body's position held), the pose held as it was, and the
// constant-velocity prediction (its rotation, and the rotation's displacement, the gyro's when there is
// one). Guesses within 1 mm and 0.05 deg of an earlier one are left out.
std::vector<PoseGuess> poseGuesses(const Eigen::Isometry3d& T_world_camera_prev, const MotionPrior& prior,
                                   const ConstantVelocityModel* velocity);

}  // namespace stm
