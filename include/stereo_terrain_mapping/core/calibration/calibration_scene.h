// Synthetic calibration data with ground truth: the front foot's marker swept through the camera's view
// (a 3-D Lissajous path, as a leg moved through its workspace), projected by a known stereo pair with
// distortion, with seeded pixel noise; and the marker rendered into images for the tracker.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/calibration/calibration_solver.h"

namespace stm {

struct CalibrationSceneConfig {
  int samples = 800;          // a 55 s sweep tracked at 15 Hz
  double pixel_noise = 0.3;   // px, Gaussian, per coordinate
  unsigned seed = 5;
  // The sweep in base_link, metres: in front of the robot, under the camera's 55 deg gaze; from 3 cm to
  // 47 cm above the ground (base_link stands 0.55 m high). Its depth range is what separates the focal
  // length from the distance and the principal point from the rotation: with half the extent, the pose
  // errors double (seeds 1-30: 0.7 mm and 0.16 deg at most as set; 3.3 mm and 0.59 deg with 400 samples
  // over a box of 0.4 x 0.44 x 0.3 m).
  Eigen::Vector3d centre{0.85, 0.0, -0.30};
  Eigen::Vector3d half_extent{0.25, 0.30, 0.22};
  int width = 640, height = 480;
};

struct CalibrationScene {
  CameraModel left, right;                  // ground truth, in the reference frame
  Eigen::Isometry3d T_base_ref = Eigen::Isometry3d::Identity();  // the reference frame (ptu_tilt_link) in base_link
  std::vector<Eigen::Vector3d> marker_base;  // the marker's path in base_link
  std::vector<CalibrationSample> samples;    // noisy pixels, marker in the reference frame
};

// The default head (config/calibration.yaml, PTU at its nominal 25 deg tilt) with lens distortion.
CalibrationScene makeCalibrationScene(const CalibrationSceneConfig& config);

// A bgr8 image of textured grey ground with a green disc of radius_px at centre (anti-aliased, 4x4 samples).
void renderMarker(const Eigen::Vector2d& centre, double radius_px, int width, int height, unsigned seed, cv::Mat* bgr);

}  // namespace stm
