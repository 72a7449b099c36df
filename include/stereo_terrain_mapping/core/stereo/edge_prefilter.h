// Edge prefilter: the paper matches on edge images, not raw intensities, so that a brightness offset or
// gain between the two cameras (or over time) does not bias the SAD. We use the horizontal Sobel response,
// clipped to +-cap and shifted to [0, 2 cap]: the x-derivative removes any intensity offset outright,
// responds to exactly the texture that constrains a horizontal disparity, and clipping bounds the effect of
// a gain difference at strong edges. It is also StereoBM's XSOBEL prefilter, so comparisons are fair.
#pragma once

#include <opencv2/core.hpp>

namespace stm {

// src: CV_8UC1. dst: CV_8UC1, same size, values in [0, 2 cap]; borders replicated.
void xSobelPrefilter(const cv::Mat& src, cv::Mat& dst, int cap);

}  // namespace stm
