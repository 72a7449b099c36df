// Writing a calibration result where the rest of the package reads it: the head's calibration yaml (the
// static transforms that launch/pipeline.launch publishes), camera_info yaml files for camera_info_manager
// (camera_calibration_parsers' format, with the pair's rectification), and the full camera models with their
// uncertainties for the record.
#pragma once

#include <string>

#include "stereo_terrain_mapping/core/calibration/calibration_solver.h"
#include "stereo_terrain_mapping/ros/calibration_yaml.h"

namespace stm {

// The optical frames' rotation in camera_link (REP-103 x forward to z forward, x right, y down).
Eigen::Matrix3d opticalInCameraLink();

// Replaces parent -> camera_link and camera_link -> camera_{left,right}_optical_frame with the solution
// (models posed in parent): camera_link midway between the optical centres, oriented as the left camera.
void applyStereoSolution(const CameraModel& left, const CameraModel& right, const std::string& parent,
                         HeadCalibration* calibration);

// Throws std::runtime_error when the file cannot be written.
void saveCalibrationYaml(const std::string& path, const HeadCalibration& calibration, const std::string& comment);

// camera_info yaml for each camera: K and the plumb_bob distortion (k1 k2 p1 p2 k3), with R and P from the
// pair's rectification (cv::stereoRectify). Terms plumb_bob cannot hold (k4, k5, p3, prism, lens centre) are
// left out and named in *warning.
void saveCameraInfoYamls(const std::string& left_path, const std::string& right_path, const CameraModel& left,
                         const CameraModel& right, int width, int height, std::string* warning);

// Every parameter of both models with its 1-sigma, and the fit statistics.
void saveSolutionYaml(const std::string& path, const StereoSolution& solution, const std::string& reference_frame);

}  // namespace stm
