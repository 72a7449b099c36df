// A fisheye lens's raw image of what the synthetic pinhole camera rendered (stm_synth --fisheye): the
// pixels of an equidistant camera (Kannala and Brandt's model, camera_info's "equidistant", Kalibr's
// pinhole-equidistant) sampled from the rendered image along the same rays. Replayed with the lens's
// camera_info (K and k1..k4 of the lens, P the rendered camera), the stereo nodelet has to rectify it back
// to the rendered geometry: an end-to-end test of the fisheye path with the renderer's ground truth.
#pragma once

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/pinhole_camera.h"

namespace stm {

struct FisheyeLens {
  cv::Size size;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Vec4d D;  // k1..k4
};

// A lens of the pinhole camera's size and centre with its focal length at the centre (the same scale
// there) and TUM-VI-like coefficients: its field of view is wider than the pinhole camera's (a corner of
// 640x480 at f 400 px sees 57 deg off the axis against 45), so every rectified pixel has a raw one.
FisheyeLens fisheyeLensFor(const PinholeCamera& pinhole);

class FisheyeView {
 public:
  FisheyeView(const PinholeCamera& pinhole, const FisheyeLens& lens);
  // The lens's image of `rendered` (the pinhole camera's, any type remap takes); black where the lens sees
  // past the rendered image.
  void apply(const cv::Mat& rendered, cv::Mat& raw) const;

 private:
  cv::Mat map_x_, map_y_;
};

}  // namespace stm
