// Depth sequences on disk for the fusion tool, benchmarks and tests:
//   7scenes: frame-%06d.depth.png (uint16 mm, 0 and 65535 invalid), camera-intrinsics.txt (3x3),
//            frame-%06d.pose.txt (4x4 camera-to-world), frame period 1/30 s
//   tum:     depth.txt ("t file" lines), 16-bit PNGs scaled by 5000, groundtruth.txt when present;
//            intrinsics given by the caller (TUM publishes them per sensor, not per sequence)
//   stm:     the synthetic renderer's layout (sequence_files.h): depth/NNNNNN.pfm, camera.yaml,
//            camera_poses.txt
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"
#include "stereo_terrain_mapping/core/common/trajectory_io.h"

namespace stm {

enum class DepthSequenceFormat { k7Scenes, kTum, kStm };
// "7scenes", "tum", "stm"; throws std::invalid_argument otherwise.
DepthSequenceFormat depthSequenceFormatFromString(const std::string& name);

class DepthSequence {
 public:
  // Throws std::runtime_error when the folder does not hold the format. tum_camera is used for "tum" only.
  DepthSequence(const std::string& dir, DepthSequenceFormat format, const PinholeCamera& tum_camera = PinholeCamera());

  const PinholeCamera& camera() const { return camera_; }
  int size() const { return static_cast<int>(stamps_.size()); }
  double stamp(int i) const { return stamps_[i]; }
  // Depth in metres, CV_32FC1, 0 where missing.
  cv::Mat depth(int i) const;
  // Ground-truth camera poses matched to the frames (by index); empty when the sequence has none.
  const std::vector<StampedPose>& truth() const { return truth_; }

 private:
  DepthSequenceFormat format_;
  std::string dir_;
  PinholeCamera camera_;
  std::vector<double> stamps_;
  std::vector<std::string> files_;
  std::vector<StampedPose> truth_;
};

}  // namespace stm
