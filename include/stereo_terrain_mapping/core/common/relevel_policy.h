// When a map levelled from a short accelerometer window re-levels (IMUs without an orientation). The
// mapping often starts with the IMU: at the first frame the accelerometer may hold a tenth of a second,
// and gravity from so short a window carries the body's vibration. On EuRoC V1_01, standing, the mean over
// 0.11 s (22 samples, what the replay's first frame had) was 0.39 deg rms (at worst 1.36 deg) off the mean
// over the whole 4.75 s; over 0.5 s 0.14 deg (0.31), over 2 s 0.045 deg (0.10). So the map, levelled at
// the start from what there is, restarts once levelled over the full window when that is in, provided the
// robot stood still all along: its camera near its first pose in map, and the camera's pose on the anchor
// (the PTU's joints) unchanged, so that the body carrying the IMU did not turn either. ROS-free; the
// mapping nodelet asks it each frame while pending().
#pragma once

#include <Eigen/Geometry>

#include "stereo_terrain_mapping/core/common/imu_attitude_buffer.h"

namespace stm {

class RelevelPolicy {
 public:
  enum class Action {
    kNone,     // not pending: nothing to do
    kWait,     // still, the full window not in yet
    kRelevel,  // still, and the full window is in: level over it and restart if that changes the levelling
    kMoved,    // the robot moved (or was lost) first: the start's levelling stays, no longer pending
  };

  // window_s: the re-levelling's accelerometer window (0: off). still_m, still_deg: how far the camera may
  // move in map, and on its anchor, and count as still. A robot that starts to walk leaves 1 cm and 0.5 deg
  // within a few frames; EuRoC's standing camera stayed within 6 mm and 0.2 deg.
  explicit RelevelPolicy(double window_s = 2.0, double still_m = 0.01, double still_deg = 0.5)
      : window_s_(window_s), still_m_(still_m), still_deg_(still_deg) {}

  // The map starts, levelled over level_window_s of accelerometer (0: from an orientation, or not
  // levelled): pending when that is less than the window.
  void start(double level_window_s, const Eigen::Isometry3d& T_map_camera, const Eigen::Isometry3d& T_anchor_camera);
  bool pending() const { return pending_; }
  double window() const { return window_s_; }

  // A frame, while pending: tracked, its pose in map, its pose on the anchor (head_known false when tf had
  // none), and the attitude over window() ending at the frame's stamp. kRelevel and kMoved end pending().
  Action check(bool tracked, const Eigen::Isometry3d& T_map_camera, bool head_known,
               const Eigen::Isometry3d& T_anchor_camera, const ImuAttitude& over_window);

 private:
  double window_s_, still_m_, still_deg_;
  bool pending_ = false;
  Eigen::Isometry3d T_map_camera_start_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_anchor_camera_start_ = Eigen::Isometry3d::Identity();
};

}  // namespace stm
