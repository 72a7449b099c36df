#include "stereo_terrain_mapping/core/synthetic/trot_motion.h"

#include <algorithm>
#include <cmath>

namespace stm {
namespace {
constexpr double kTwoPi = 6.283185307179586;
const Eigen::Vector3d kGravity_map(0.0, 0.0, -9.80665);
}  // namespace

TrotMotion::TrotMotion(const TrotConfig& config, const TerrainScene& scene) : config_(config) {
  // Ground profile under the body: Gaussian-weighted mean height across a 0.5 m wide strip, sampled every
  // 1 cm. These samples become the control points of a cubic B-spline, so the body height is C2 and the
  // simulated accelerometer sees no impulses.
  const SceneConfig& sc = scene.config();
  profile_x0_ = sc.x_min_m;
  const int n = static_cast<int>((sc.x_max_m - sc.x_min_m) / profile_dx_) + 1;
  const double sigma = config_.ground_smoothing_m;
  const int half = static_cast<int>(std::ceil(3 * sigma / profile_dx_));
  std::vector<double> raw(n);
  for (int i = 0; i < n; ++i) {
    double s = 0.0;
    for (int k = -12; k <= 12; ++k) s += scene.height(profile_x0_ + i * profile_dx_, k * 0.02);
    raw[i] = s / 25.0;
  }
  profile_.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    double sw = 0.0, s = 0.0;
    for (int k = -half; k <= half; ++k) {
      const int j = std::clamp(i + k, 0, n - 1);
      const double w = std::exp(-0.5 * (k * profile_dx_) * (k * profile_dx_) / (sigma * sigma));
      sw += w;
      s += w * raw[j];
    }
    profile_[i] = s / sw;
  }
}

double TrotMotion::ground(double x) const {
  const double g = (x - profile_x0_) / profile_dx_;
  const int i = static_cast<int>(std::floor(g));
  const double t = g - i;
  const int n = static_cast<int>(profile_.size());
  auto p = [&](int k) { return profile_[std::clamp(k, 0, n - 1)]; };
  const double b0 = (1 - t) * (1 - t) * (1 - t) / 6.0;
  const double b1 = (3 * t * t * t - 6 * t * t + 4) / 6.0;
  const double b2 = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6.0;
  const double b3 = t * t * t / 6.0;
  return b0 * p(i - 1) + b1 * p(i) + b2 * p(i + 1) + b3 * p(i + 2);
}

double TrotMotion::groundSlope(double x) const {
  const double h = 1e-4;
  return (ground(x + h) - ground(x - h)) / (2 * h);
}

void TrotMotion::rpy(double t, double* roll, double* pitch, double* yaw) const {
  const double fs = config_.step_frequency_hz, fg = 0.5 * fs;
  const double x = config_.step_length_m * fs * t;
  *roll = config_.roll_amplitude_rad * std::sin(kTwoPi * fg * t);
  // Body pitch follows half the ground slope (nose up on a rising stair: negative pitch in REP-103); a
  // quadruped climbing stairs keeps its body flatter than the stairs.
  *pitch = config_.pitch_amplitude_rad * std::sin(kTwoPi * fs * t + 0.7) -
           0.5 * std::atan(groundSlope(x + 0.3));
  *yaw = config_.yaw_amplitude_rad * std::sin(kTwoPi * fg * t + 1.3);
}

Eigen::Isometry3d TrotMotion::T_map_base(double t) const {
  const double fs = config_.step_frequency_hz;
  const double x = config_.step_length_m * fs * t;
  double roll, pitch, yaw;
  rpy(t, &roll, &pitch, &yaw);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromRpy(roll, pitch, yaw);
  T.translation() = Eigen::Vector3d(x, 0.0,
                                    ground(x) + config_.body_height_m +
                                        config_.heave_amplitude_m * std::sin(kTwoPi * fs * t + 0.3));
  return T;
}

BodyState TrotMotion::state(double t) const {
  BodyState s;
  s.T_map_base = T_map_base(t);
  const double h = 1e-4;
  const Eigen::Matrix3d Rm = T_map_base(t - h).linear(), Rp = T_map_base(t + h).linear();
  const Eigen::AngleAxisd aa(Rm.transpose() * Rp);
  // Body-frame angular velocity: log(R(t-h)^T R(t+h)) / 2h, expressed at the midpoint (= t).
  s.omega_base = aa.axis() * aa.angle() / (2 * h);
  const double ha = 1e-3;
  const Eigen::Vector3d a_map = (T_map_base(t + ha).translation() - 2 * s.T_map_base.translation() +
                                 T_map_base(t - ha).translation()) /
                                (ha * ha);
  s.specific_force_base = s.T_map_base.linear().transpose() * (a_map - kGravity_map);
  return s;
}

void TrotMotion::ptuJoints(double t, double* pan_rad, double* tilt_rad) const {
  double roll, pitch, yaw;
  rpy(t, &roll, &pitch, &yaw);
  *pan_rad = config_.pan_nominal_rad - config_.ptu_compensation * yaw;
  *tilt_rad = config_.tilt_nominal_rad - config_.ptu_compensation * pitch;
}

}  // namespace stm
