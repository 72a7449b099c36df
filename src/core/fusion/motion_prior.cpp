#include "stereo_terrain_mapping/core/fusion/motion_prior.h"

namespace stm {

void ConstantVelocityModel::addPose(double t, const Eigen::Isometry3d& T_world_camera) {
  if (!std::isfinite(t)) {
    poses_.clear();
    return;
  }
  if (!poses_.empty() && (t <= poses_.back().first || t - poses_.back().first > max_gap_s_)) poses_.clear();
  poses_.emplace_back(t, T_world_camera);
  while (poses_.size() > 2 && t - poses_.front().first > window_s_ + 1e-6) poses_.pop_front();
}

bool ConstantVelocityModel::predict(double t, Eigen::Isometry3d* T_world_camera) const {
  if (poses_.size() < 2 || !std::isfinite(t)) return false;
  const double t_first = poses_.front().first, t_last = poses_.back().first;
  const double span_s = t_last - t_first, ahead_s = t - t_last;
  if (span_s <= 0.0 || ahead_s <= 0.0 || ahead_s > max_gap_s_) return false;
  const Eigen::Isometry3d& T_last = poses_.back().second;
  const Eigen::Isometry3d span = poses_.front().second.inverse() * T_last;  // in the camera frame
  *T_world_camera = T_last * scaleMotion(span, ahead_s / span_s);
  return true;
}

Eigen::Isometry3d cameraMotionFromGyro(const Eigen::Isometry3d& T_imu_camera_prev, const Eigen::Quaterniond& dR_imu,
                                       const Eigen::Isometry3d& T_imu_camera_now) {
  Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
  turn.linear() = dR_imu.normalized().toRotationMatrix();
  return T_imu_camera_prev.inverse() * turn * T_imu_camera_now;
}

void setGyroMotion(const Eigen::Isometry3d& camera_motion, MotionPrior* prior) {
  prior->has_rotation = true;
  prior->rotation = Eigen::Quaterniond(camera_motion.linear()).normalized();
  prior->rotation_translation = camera_motion.translation();
}

Eigen::Isometry3d scaleMotion(const Eigen::Isometry3d& T, double s) {
  // log on SE(3): rotation vector w (angle theta), translation t = V(w) u; then exp of s (w, u).
  const Eigen::AngleAxisd aa(T.linear());
  const double theta = aa.angle();
  const Eigen::Vector3d axis = aa.axis();
  auto V = [&axis](double phi) {
    Eigen::Matrix3d K;
    K << 0, -axis.z(), axis.y(), axis.z(), 0, -axis.x(), -axis.y(), axis.x(), 0;
    if (std::fabs(phi) < 1e-9) return Eigen::Matrix3d(Eigen::Matrix3d::Identity() + 0.5 * phi * K);
    return Eigen::Matrix3d(Eigen::Matrix3d::Identity() + (1.0 - std::cos(phi)) / phi * K +
                           (phi - std::sin(phi)) / phi * K * K);
  };
  const Eigen::Vector3d u = V(theta).inverse() * T.translation();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::AngleAxisd(s * theta, axis).toRotationMatrix();
  out.translation() = V(s * theta) * (s * u);
  return out;
}

namespace {

bool nearlySame(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d d = a.inverse() * b;
  return d.translation().norm() < 1e-3 && Eigen::AngleAxisd(d.linear()).angle() < 0.05 * M_PI / 180.0;
}

}  // namespace

std::vector<PoseGuess> poseGuesses(const Eigen::Isometry3d& T_prev, const MotionPrior& prior,
                                   const ConstantVelocityModel* velocity) {
  std::vector<PoseGuess> out;
  auto add = [&out](const Eigen::Isometry3d& T, const char* source) {
    for (const PoseGuess& g : out)
      if (nearlySame(g.T_world_camera, T)) return;
    out.push_back({T, source});
  };
  const Eigen::Matrix3d R_gyro = prior.rotation.normalized().toRotationMatrix();
  if (prior.has_motion) add(T_prev * prior.motion, "odom");
  Eigen::Isometry3d gyro_motion = Eigen::Isometry3d::Identity();
  gyro_motion.linear() = R_gyro;
  gyro_motion.translation() = prior.rotation_translation;
  if (prior.has_rotation) add(T_prev * gyro_motion, "gyro");
  add(T_prev, "held");
  // Last: from the held pose ICP converged better on the synthetic trot (stride 3 without a gyro: ATE 4.3
  // against 14.3 mm with this guess first), whose surge and pitch oscillate at the step frequency; the
  // prediction is for the frames the other guesses lose.
  Eigen::Isometry3d predicted;
  if (velocity && velocity->predict(prior.stamp_s, &predicted)) {
    // The prediction's translation is the walking speed's (the window averages the sway out); the gyro adds
    // this frame's rotation and the sway that rotation gives the camera.
    if (prior.has_rotation) {
      predicted.linear() = T_prev.linear() * R_gyro;
      predicted.translation() += T_prev.linear() * prior.rotation_translation;
    }
    add(predicted, "constant velocity");
  }
  return out;
}

}  // namespace stm
