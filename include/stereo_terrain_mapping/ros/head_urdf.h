// The head's URDF, generated from the calibration (config/calibration.yaml) and the PTU's limits, so that
// the geometry has one source: base_link -> ptu_base_link (fixed) -> ptu_pan_link (revolute "ptu_pan", about
// z) -> ptu_tilt_link (revolute "ptu_tilt", about y, positive down, at ptu_pan_to_tilt_xyz) -> camera_link
// (fixed) -> the optical frames (fixed); every other static transform of the calibration becomes a fixed
// joint as well. robot_state_publisher turns it and ptu/joint_states into tf; rviz draws it.
#pragma once

#include <string>

#include "stereo_terrain_mapping/core/ptu/ptu_limits.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"

namespace stm {

struct HeadUrdfOptions {
  std::string robot_name = "stereo_terrain_mapping_head";
  std::string ptu_base_frame = "ptu_base_link", pan_frame = "ptu_pan_link", tilt_frame = "ptu_tilt_link";
  std::string pan_joint = "ptu_pan", tilt_joint = "ptu_tilt";
  bool visuals = true;  // boxes and a cylinder roughly the PTU-D46's and a stereo bar's size, for rviz
};

// Throws std::runtime_error when a static transform's child has two parents or the chain has no root.
std::string headUrdf(const HeadCalibration& calibration, const PtuLimits& limits,
                     const HeadUrdfOptions& options = HeadUrdfOptions());

}  // namespace stm
