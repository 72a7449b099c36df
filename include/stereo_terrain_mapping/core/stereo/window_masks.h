// Where a real camera's image cannot give depth, whatever the matcher returns: windows that are mostly
// saturated and flat (an over-exposed window or lamp: flat 255 on both sides, any shift matches) and, optionally,
// windows with too little texture (the edge image nearly flat: the SAD minimum is noise). Both are
// computed on the left (reference) image with box filters of the matcher's window, and clear the
// disparity to NaN where they hit.
#pragma once

#include <opencv2/core.hpp>

namespace stm {

struct WindowMaskConfig {
  int window_size = 9;                 // px, the matcher's
  int saturation_level = 250;          // grey levels: at or above is saturated; 0 = off
  double max_saturated_fraction = 0.5; // of the window's pixels
  double saturated_texture = 1.0;      // ... and a mean |edge response| below this, grey levels
  double texture_threshold = 0.0;      // mean |edge response| in the window, grey levels; 0 = off
  int prefilter_cap = 31;              // the edge image holds cap + clip(sobel, +-cap)
};

// Clears (NaN) the disparities of the windows the masks reject; returns how many valid ones it cleared.
// left: the rectified left image (CV_8UC1); left_edges: its prefiltered edge image (CV_8UC1), used only
// with a texture threshold. scratch: reused buffers.
int maskUnreliableWindows(const cv::Mat& left, const cv::Mat& left_edges, const WindowMaskConfig& config,
                          cv::Mat* disparity, cv::Mat* scratch_a, cv::Mat* scratch_b);

}  // namespace stm
