#include "stereo_terrain_mapping/core/ptu/gaze_controller.h"

#include <algorithm>
#include <cmath>

namespace stm {
namespace {
double wrapNear(double a, double ref) { return ref + std::remainder(a - ref, 2.0 * M_PI); }

Eigen::Quaterniond rotatedBy(const Eigen::Quaterniond& q, const Eigen::Vector3d& omega, double dt) {
  const Eigen::Vector3d w = omega * dt;
  const double angle = w.norm();
  if (angle < 1e-12) return q;
  return (q * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle))).normalized();
}
}  // namespace

double bodyYaw(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

void directionAngles(const Eigen::Vector3d& dir, double* pitch_down, double* yaw) {
  const Eigen::Vector3d d = dir.normalized();
  *pitch_down = std::asin(std::clamp(-d.z(), -1.0, 1.0));
  *yaw = std::atan2(d.y(), d.x());
}

PointingKinematics::PointingKinematics(const CameraHeadConfig& head) {
  R_base_ptubase_ = head.T_base_ptu_base.linear();
  axis_in_tilt_ = head.T_ptu_tilt_camera.linear() * head.T_camera_left_optical.linear() * Eigen::Vector3d::UnitZ();
}

Eigen::Vector3d PointingKinematics::opticalAxisInBase(const PanTilt& j) const {
  return R_base_ptubase_ * Eigen::AngleAxisd(j.pan, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(j.tilt, Eigen::Vector3d::UnitY()) * axis_in_tilt_;
}

PanTilt PointingKinematics::solve(const Eigen::Vector3d& dir_base, const PanTilt& near) const {
  const Eigen::Vector3d d = (R_base_ptubase_.transpose() * dir_base).normalized();
  const Eigen::Vector3d& m = axis_in_tilt_;
  // The pan turns about z, so the tilt alone sets the axis' z: (Ry(t) m)_z = r cos(t + phi) = d_z.
  const double r = std::hypot(m.x(), m.z());
  const double phi = std::atan2(m.x(), m.z());
  const double c = std::acos(std::clamp(d.z() / std::max(r, 1e-9), -1.0, 1.0));
  const double t1 = wrapNear(c - phi, near.tilt), t2 = wrapNear(-c - phi, near.tilt);
  PanTilt out;
  out.tilt = std::abs(t1 - near.tilt) <= std::abs(t2 - near.tilt) ? t1 : t2;
  const Eigen::Vector3d v = Eigen::AngleAxisd(out.tilt, Eigen::Vector3d::UnitY()) * m;
  out.pan = wrapNear(std::atan2(d.y(), d.x()) - std::atan2(v.y(), v.x()), near.pan);
  return out;
}

GazeController::GazeController(const GazeConfig& gaze, const PdGains& gains, const CameraHeadConfig& head)
    : gaze_(gaze), gains_(gains), kinematics_(head) {}

void GazeController::reset() {
  heading_set_ = false;
  have_reading_ = false;
  last_cmd_ = rate_est_ = PanTilt();
}

Eigen::Vector3d GazeController::desiredGaze() const {
  const double p = gaze_.gaze_pitch_rad;
  return {std::cos(p) * std::cos(heading_), std::cos(p) * std::sin(heading_), -std::sin(p)};
}

void GazeController::updateHeading(const Eigen::Quaterniond& q, double t) {
  const double yaw = bodyYaw(q);
  if (!heading_set_ || t < heading_time_) {  // first sample, or time went backwards: start over
    heading_ = yaw;
    heading_time_ = t;
    heading_set_ = true;
    return;
  }
  const double dt = t - heading_time_;
  const double a = gaze_.heading_time_constant_s > 0 ? 1.0 - std::exp(-dt / gaze_.heading_time_constant_s) : 1.0;
  heading_ = std::remainder(heading_ + a * std::remainder(yaw - heading_, 2.0 * M_PI), 2.0 * M_PI);
  heading_time_ = t;
}

GazeSetpoint GazeController::setpoint(const Eigen::Quaterniond& q, const Eigen::Vector3d& omega) const {
  // Body attitude now, lead_s ahead and a little beyond: the set-point and its rate from the gyro, with
  // no differencing of noisy attitudes.
  constexpr double kEps = 1e-3;
  const Eigen::Vector3d gaze = desiredGaze();
  const PanTilt nominal = kinematics_.solve(q.conjugate() * gaze, PanTilt{0.0, 0.4});
  const Eigen::Quaterniond q_lead = rotatedBy(q, omega, gains_.lead_s);
  const Eigen::Quaterniond q_next = rotatedBy(q_lead, omega, kEps);
  GazeSetpoint sp;
  sp.position = kinematics_.solve(q_lead.conjugate() * gaze, nominal);
  const PanTilt next = kinematics_.solve(q_next.conjugate() * gaze, sp.position);
  sp.rate.pan = (next.pan - sp.position.pan) / kEps;
  sp.rate.tilt = (next.tilt - sp.position.tilt) / kEps;
  sp.desired_yaw = heading_;
  return sp;
}

GazeSetpoint GazeController::fixedSetpoint(const PanTilt& joints) {
  GazeSetpoint sp;
  sp.position = joints;
  return sp;
}

double GazeController::axisCommand(double sp, double sp_rate, double measured, double measured_rate,
                                   const JointRange& range) const {
  sp = std::clamp(sp, range.min_rad, range.max_rad);
  const double e = sp - measured;
  const double e_rate = sp_rate - measured_rate;
  double feedback = gains_.kp * (e + gains_.kd * e_rate);
  // An acceleration-limited axis must start braking sqrt(2 a d) before the target or it overshoots: on a
  // large step (a manual move, a reconnect) the feedback follows that curve, with a margin for latency.
  if (range.acceleration_rad_s2 > 0.0) {
    const double brake = std::sqrt(2.0 * 0.8 * range.acceleration_rad_s2 * std::abs(e));
    feedback = std::clamp(feedback, -brake, brake);
  }
  const double u = gains_.feedforward * sp_rate + feedback;
  return std::clamp(u, -range.max_speed_rad_s, range.max_speed_rad_s);
}

PanTilt GazeController::command(const GazeSetpoint& sp, const PtuJointReading& reading, double t) {
  if (have_reading_ && reading.stamp > last_stamp_) {
    const double dt = reading.stamp - last_stamp_;
    const double a = gains_.rate_filter_s > 0 ? 1.0 - std::exp(-dt / gains_.rate_filter_s) : 1.0;
    rate_est_.pan += a * ((reading.pan_rad - last_reading_.pan) / dt - rate_est_.pan);
    rate_est_.tilt += a * ((reading.tilt_rad - last_reading_.tilt) / dt - rate_est_.tilt);
  }
  if (!have_reading_ || reading.stamp > last_stamp_) {
    last_reading_ = {reading.pan_rad, reading.tilt_rad};
    last_stamp_ = reading.stamp;
    have_reading_ = true;
  }
  // The reading is a round trip old: carry it forward with the velocity last commanded.
  const double age = std::clamp(t - reading.stamp, 0.0, 0.1);
  const double pan_now = reading.pan_rad + last_cmd_.pan * age;
  const double tilt_now = reading.tilt_rad + last_cmd_.tilt * age;
  last_cmd_.pan = axisCommand(sp.position.pan, sp.rate.pan, pan_now, rate_est_.pan, pan_range_);
  last_cmd_.tilt = axisCommand(sp.position.tilt, sp.rate.tilt, tilt_now, rate_est_.tilt, tilt_range_);
  return last_cmd_;
}

}  // namespace stm
