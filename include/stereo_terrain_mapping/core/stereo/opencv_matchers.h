// OpenCV's StereoBM and StereoSGBM set up with our range, window and speckle filter: the peers that the
// benchmark, the accuracy test and stm_disparity compare against.
#pragma once

#include <memory>

#include <opencv2/calib3d.hpp>

#include "stereo_terrain_mapping/core/stereo/stereo_config.h"

namespace stm {

class OpenCvMatcher {
 public:
  enum class Kind { kBm, kSgbm };
  OpenCvMatcher(Kind kind, const StereoConfig& config);
  // left, right: CV_8UC1. disparity: CV_32FC1 pixels, NaN where OpenCV reports none.
  void compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity);

 private:
  Kind kind_;
  cv::Ptr<cv::StereoMatcher> matcher_;
  cv::Mat fixed_point_;
};

}  // namespace stm
