// The paper's disparity filter (section IV-A.2), then a speckle filter.
#pragma once

#include <opencv2/core.hpp>

namespace stm {

// For every invalid (NaN) pixel: the previous frame's value where that is valid (if `previous` is given and
// of the same size), else the median of its 3x3 neighbourhood, with invalid neighbours counted as +inf,
// exactly as the paper's pseudo-code reads: a hole is filled only when most of its neighbourhood is valid.
// Reads from `disparity` as it was on entry (one pass, no cascade); writes in place.
void fillDisparityHoles(cv::Mat& disparity, const cv::Mat& previous, bool use_previous, bool use_median);

// Removes connected regions (4-neighbours whose disparities differ by at most max_diff_px) of at most
// max_size pixels, setting them to NaN. Uses cv::filterSpeckles on a 1/16 px fixed-point copy.
// `scratch` is a caller-owned buffer reused across frames.
void filterDisparitySpeckles(cv::Mat& disparity, int max_size, double max_diff_px, cv::Mat& scratch);

// Z = f * b / d, NaN where d is invalid or not positive. depth: CV_32FC1.
void disparityToDepth(const cv::Mat& disparity, double focal_px, double baseline_m, cv::Mat& depth);

}  // namespace stm
