// Writes the synthetic sequence as a rosbag on the package's topics (README, "Topics").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <rosbag/bag.h>

#include "stereo_terrain_mapping/core/synthetic/fisheye_view.h"
#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"

#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

namespace stm {

// Writes /tf_static latched, as tf2_ros' static broadcaster publishes it, so that rosbag play re-latches it
// for subscribers that join late. callerid: the writing tool, for the connection header.
void writeLatchedTfStatic(rosbag::Bag* bag, const tf2_msgs::TFMessage& statics, const ros::Time& t,
                          const std::string& callerid);

// An imu/data message with the rates and accelerations; the orientation is left to the caller (identity with
// orientation_covariance[0] = -1, REP-145's "none", until it sets one).
sensor_msgs::Imu imuMessage(const ros::Time& t, const std::string& frame, const Eigen::Vector3d& angular_velocity,
                            const Eigen::Vector3d& linear_acceleration);

class SequenceBagWriter {
 public:
  SequenceBagWriter(const std::string& path, const SyntheticSequence& sequence,
                    const std::vector<StaticTransform>& statics);
  // Streams that do not depend on rendering: /tf_static (latched), /imu/data, /ptu/joint_states and the
  // pan/tilt /tf. Call once. joint_tf false: no pan/tilt /tf (and no /tf_static when statics is empty), as a
  // robot records whose head's tf comes from robot_state_publisher at replay.
  void writeMotionStreams(bool joint_tf = true);
  // One camera frame: images, camera_info, ground truth depth and poses.
  void writeFrame(int k, const StereoFrame& frame);
  // From now on both cameras through a fisheye lens (core/synthetic/fisheye_view.h): the raw images are
  // the lens's, camera_info gives its K and k1..k4 as "equidistant" with the rendered camera as P. The
  // ground truth depth stays the rendered (rectified) camera's.
  void setFisheye(const FisheyeLens& lens);
  void close() { bag_.close(); }

 private:
  rosbag::Bag bag_;
  const SyntheticSequence& sequence_;
  std::vector<StaticTransform> statics_;
  std::unique_ptr<FisheyeView> fisheye_;
  FisheyeLens lens_;
};

}  // namespace stm
