// Rectification of a calibrated stereo pair: the undistort-rectify maps are computed once per calibration
// change, then each frame costs one remap per image. A pair that is already rectified (no distortion, no
// rectifying rotation, P = K) passes through untouched, with no copy.
#pragma once

#include <opencv2/core.hpp>

namespace stm {

struct CameraCalibration {
  cv::Size size;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Mat D;  // distortion coefficients (plumb_bob / rational_polynomial), may be empty
  cv::Matx33d R = cv::Matx33d::eye();
  cv::Matx34d P = cv::Matx34d::zeros();

  bool operator==(const CameraCalibration& o) const;
  bool isRectified() const;
};

class StereoRectifier {
 public:
  // Returns false when the calibration is unusable (zero focal length, empty size).
  bool setCalibration(const CameraCalibration& left, const CameraCalibration& right);
  bool passthrough() const { return passthrough_; }
  // Views of the inputs in passthrough mode, remapped images otherwise.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat& left_rect, cv::Mat& right_rect);
  int mapComputations() const { return map_computations_; }  // how often the maps were (re)computed

 private:
  CameraCalibration left_, right_;
  bool has_calibration_ = false;
  bool passthrough_ = true;
  cv::Mat map_left_[2], map_right_[2];
  int map_computations_ = 0;
};

}  // namespace stm
