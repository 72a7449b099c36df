// Writes the synthetic sequence as a rosbag on the package's topics (README, "Topics").
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <rosbag/bag.h>

#include "stereo_terrain_mapping/core/synthetic/synthetic_sequence.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"

namespace stm {

class SequenceBagWriter {
 public:
  SequenceBagWriter(const std::string& path, const SyntheticSequence& sequence,
                    const std::vector<StaticTransform>& statics);
  // Streams that do not depend on rendering: /tf_static (latched), /imu/data, /ptu/joint_states and the
  // pan/tilt /tf. Call once.
  void writeMotionStreams();
  // One camera frame: images, camera_info, ground truth depth and poses.
  void writeFrame(int k, const StereoFrame& frame);
  void close() { bag_.close(); }

 private:
  rosbag::Bag bag_;
  const SyntheticSequence& sequence_;
  std::vector<StaticTransform> statics_;
};

}  // namespace stm
