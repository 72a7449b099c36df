// Motion compensation for the pan/tilt head (paper section IV-C): from the body's attitude (the IMU) and a
// desired gaze, the pan and tilt set-points that hold the camera's optical axis still in the world, and a
// PD position loop per axis that turns them into velocity commands.
//
// The gaze is a direction: pitched gaze_pitch below the horizon, heading with the body's yaw through a
// low-pass so that the gait's yaw sway is cancelled while turns are followed. A pan-tilt head has two
// axes, so it can hold a direction but not the roll about it: the set-points are the exact two-axis
// solution for the optical axis, and the image still rolls with the body's roll (about the optical axis
// component of it), which ICP has to absorb.
#pragma once

#include <Eigen/Geometry>

#include "stereo_terrain_mapping/core/ptu/ptu_driver.h"
#include "stereo_terrain_mapping/core/head/camera_head.h"

namespace stm {

struct GazeConfig {
  double gaze_pitch_rad = 0.9599310885968813;  // 55 deg below the horizon, as in the paper
  double heading_time_constant_s = 1.0;        // low-pass of the body's yaw that the gaze heads with
};

struct PdGains {
  double kp = 30.0;           // 1/s: velocity per radian of position error
  double kd = 0.02;           // s: on the error's rate, damps the unit's acceleration-limited response
  double feedforward = 1.0;   // of the set-point's own rate, from the gyro
  double lead_s = 0.0;        // s: set-points predicted this far ahead, for a link slower than the loop assumes
  double rate_filter_s = 0.03;  // time constant of the measured-rate low-pass used by the D term
};

struct PanTilt {
  double pan = 0.0, tilt = 0.0;
};

// The head's geometry reduced to what pointing needs: the optical axis in the tilt link and the pan axis
// in base_link.
class PointingKinematics {
 public:
  explicit PointingKinematics(const CameraHeadConfig& head = CameraHeadConfig());
  // Optical axis in base_link for the given joints.
  Eigen::Vector3d opticalAxisInBase(const PanTilt& joints) const;
  // The joints that point the optical axis along dir_base (unit vector); of the two solutions, the one
  // nearer to near. Exact where the direction is reachable; else the nearest tilt.
  PanTilt solve(const Eigen::Vector3d& dir_base, const PanTilt& near) const;

 private:
  Eigen::Matrix3d R_base_ptubase_;
  Eigen::Vector3d axis_in_tilt_;  // optical z in ptu_tilt_link
};

struct GazeSetpoint {
  PanTilt position;  // rad, predicted lead_s ahead
  PanTilt rate;      // rad/s
  double desired_yaw = 0.0;
};

class GazeController {
 public:
  GazeController(const GazeConfig& gaze, const PdGains& gains, const CameraHeadConfig& head = CameraHeadConfig());

  void setGains(const PdGains& gains) { gains_ = gains; }
  void setGaze(const GazeConfig& gaze) { gaze_ = gaze; }
  const PdGains& gains() const { return gains_; }
  const GazeConfig& gaze() const { return gaze_; }
  void setRanges(const JointRange& pan, const JointRange& tilt) { pan_range_ = pan; tilt_range_ = tilt; }

  // The desired optical axis in the world for the current heading.
  Eigen::Vector3d desiredGaze() const;
  double heading() const { return heading_; }
  // Updates the heading low-pass with the body attitude at time t (seconds).
  void updateHeading(const Eigen::Quaterniond& q_world_base, double t);
  // Set-points for the attitude and body angular velocity (base_link, rad/s), predicted lead_s ahead.
  GazeSetpoint setpoint(const Eigen::Quaterniond& q_world_base, const Eigen::Vector3d& omega_base) const;
  // A fixed set-point (manual positioning): the same loop tracks it.
  static GazeSetpoint fixedSetpoint(const PanTilt& joints);

  // One PD cycle: the velocity commands (rad/s) for a reading stamped at reading.stamp, issued at time t.
  PanTilt command(const GazeSetpoint& sp, const PtuJointReading& reading, double t);
  void reset();

 private:
  double axisCommand(double sp, double sp_rate, double measured, double measured_rate,
                     const JointRange& range) const;

  GazeConfig gaze_;
  PdGains gains_;
  PointingKinematics kinematics_;
  JointRange pan_range_{-M_PI, M_PI, 2.5}, tilt_range_{-M_PI_2, M_PI_2, 2.5};
  double heading_ = 0.0, heading_time_ = 0.0;
  bool heading_set_ = false;
  PanTilt last_cmd_, rate_est_, last_reading_;
  double last_stamp_ = 0.0;
  bool have_reading_ = false;
};

// The yaw of a body attitude: the heading of its x axis in the horizontal plane.
double bodyYaw(const Eigen::Quaterniond& q_world_base);
// Elevation (negative below the horizon) and azimuth of a direction.
void directionAngles(const Eigen::Vector3d& dir, double* pitch_down, double* yaw);

}  // namespace stm
