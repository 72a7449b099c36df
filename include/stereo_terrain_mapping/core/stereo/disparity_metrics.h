// Scores a disparity map against ground truth, Middlebury style.
#pragma once

#include <opencv2/core.hpp>

namespace stm {

struct DisparityScore {
  double bad1 = 0.0;     // share of GT pixels whose estimate is missing or off by more than 1 px
  double bad2 = 0.0;     // ... more than 2 px
  double density = 0.0;  // share of GT pixels with an estimate
  double mae = 0.0;      // mean absolute error over GT pixels that have an estimate, px
  double median_abs = 0.0;
  int gt_pixels = 0;
};

// estimate: CV_32FC1, NaN or non-positive = missing. truth: CV_32FC1, pixels with truth <= 0 or non-finite
// are ignored. mask (optional CV_8UC1): only non-zero pixels are scored.
DisparityScore scoreDisparity(const cv::Mat& estimate, const cv::Mat& truth, const cv::Mat& mask = cv::Mat());

}  // namespace stm
