// The calibration yaml (config/calibration.yaml): the head's static transforms, read with yaml-cpp for tools
// and from the parameter server for nodelets.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <XmlRpcValue.h>
#include <ros/node_handle.h>

#include "stereo_terrain_mapping/core/head/camera_head.h"

namespace stm {

struct StaticTransform {
  std::string parent;
  std::string child;
  Eigen::Isometry3d T_parent_child = Eigen::Isometry3d::Identity();
};

struct HeadCalibration {
  std::vector<StaticTransform> transforms;
  Eigen::Vector3d pan_to_tilt_m{0.0, 0.0, 0.05};
};

// Reads a calibration yaml file. Throws std::runtime_error naming the file and the faulty entry.
HeadCalibration loadCalibrationYaml(const std::string& path);

// Parses the `static_transforms` list as the parameter server holds it. Throws std::runtime_error.
std::vector<StaticTransform> staticTransformsFromXmlRpc(XmlRpc::XmlRpcValue& list);

// The calibration as a nodelet holds it when config/calibration.yaml is loaded into its private namespace
// (~static_transforms, ~ptu_pan_to_tilt_xyz). False with *why when the list is missing or malformed.
bool headCalibrationFromParams(const ros::NodeHandle& pnh, HeadCalibration* calibration, std::string* why);

// The head's kinematic chain from the calibration: needs base_link->ptu_base_link,
// ptu_tilt_link->camera_link and camera_link->camera_{left,right}_optical_frame. Throws when one is missing.
CameraHeadConfig cameraHeadFromCalibration(const HeadCalibration& calibration);

}  // namespace stm
