// The IMU's recent attitude, for levelling the map: its own orientation when it gives one, else gravity from
// a window of its accelerometer (gravity_levelling.h). ROS-free; the mapping nodelet fills it from imu/data
// and asks it at the first frame. Not thread-safe: the caller locks.
#pragma once

#include <deque>
#include <string>
#include <utility>

#include <Eigen/Geometry>

namespace stm {

struct ImuAttitude {
  bool ok = false;
  // Not ok, but samples still arriving may settle it (an accelerometer window that is short or too spread,
  // or an IMU seen without any usable sample yet): worth waiting a little.
  bool wait = false;
  Eigen::Matrix3d R_world_imu = Eigen::Matrix3d::Identity();  // z up; the yaw is arbitrary from gravity
  std::string source;                                         // "IMU orientation", "accelerometer (...)"
  // From the accelerometer: the time its samples span (s; 0 for an orientation). Shorter than the window
  // asked for when the IMU has not been running that long.
  double window_s = 0.0;
};

class ImuAttitudeBuffer {
 public:
  // keep_s: history kept (s); orientation_gap_s: the longest distance in time from the asked stamp to an
  // orientation used; gravity_window_s: the accelerometer window that ends at the stamp.
  explicit ImuAttitudeBuffer(double keep_s = 2.0, double orientation_gap_s = 0.1, double gravity_window_s = 0.5)
      : keep_s_(keep_s), orientation_gap_s_(orientation_gap_s), gravity_window_s_(gravity_window_s) {}

  void addOrientation(double t, const Eigen::Quaterniond& q_world_imu);
  void addAcceleration(double t, const Eigen::Vector3d& a_imu);
  void noteSample() { seen_ = true; }  // an IMU message arrived, usable or not
  void clear();

  // The orientation nearest t within orientation_gap_s; else gravity over the accelerometer window
  // [t - window_s, t + 5 ms], window_s gravity_window_s when negative (at most keep_s is kept).
  ImuAttitude attitudeAt(double t, double window_s = -1.0) const;

 private:
  double keep_s_, orientation_gap_s_, gravity_window_s_;
  bool seen_ = false;
  std::deque<std::pair<double, Eigen::Quaterniond>> orientations_;
  std::deque<std::pair<double, Eigen::Vector3d>> accelerations_;
};

// The rotation map <- anchor that levels the anchor frame (roll and pitch removed) and keeps its heading, so
// that map's x stays the robot's forward at the start: Rz(-yaw) R_world_anchor.
Eigen::Matrix3d levellingRotation(const Eigen::Matrix3d& R_world_anchor);

// The anchor's roll and pitch that a levelling removes, degrees (for the log and diagnostics).
Eigen::Vector2d levelledRollPitchDeg(const Eigen::Matrix3d& levelling);

}  // namespace stm
