// Loaders for the real stereo pairs in shared/data (see its README for file names and GT scales).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace stm {

struct StereoSample {
  std::string name;
  cv::Mat left, right;  // CV_8UC1
  cv::Mat truth;        // CV_32FC1 disparity, pixels; 0 = unknown
  int min_disparity = 0;
  int num_disparities = 64;  // covers the scene's GT range
  bool middlebury = false;
};

// Middlebury 2001/2003: tsukuba, venus, teddy, cones. Throws std::runtime_error when files are missing.
std::vector<StereoSample> loadMiddlebury(const std::string& data_dir);
// KITTI 2015: the three pairs, GT from disp_noc_0 (sparse, lower image only).
std::vector<StereoSample> loadKitti(const std::string& data_dir);

}  // namespace stm
