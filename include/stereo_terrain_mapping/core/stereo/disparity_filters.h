// The paper's disparity filter (section IV-A.2); its speckle filter is core/common/speckle_filter.h.
#pragma once

#include <opencv2/core.hpp>

namespace stm {

// For every invalid (NaN) pixel: the previous frame's value where that is valid (if `previous` is given and
// of the same size), else the median of its 3x3 neighbourhood, with invalid neighbours counted as +inf,
// exactly as the paper's pseudo-code reads: a hole is filled only when most of its neighbourhood is valid.
// Reads from `disparity` as it was on entry (one pass, no cascade); writes in place.
void fillDisparityHoles(cv::Mat& disparity, const cv::Mat& previous, bool use_previous, bool use_median);

// Z = f * b / (d - doffs), NaN where d is invalid or d - doffs not positive. doffs: the rectified pair's
// principal-point difference cx_left - cx_right (0 for a pair rectified to zero disparity at infinity;
// image_geometry's StereoCameraModel::getZ has the same rule). depth: CV_32FC1.
void disparityToDepth(const cv::Mat& disparity, double focal_px, double baseline_m, cv::Mat& depth,
                      double doffs_px = 0.0);

}  // namespace stm
