#include "stereo_terrain_mapping/core/stereo/window_masks.h"

#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>

namespace stm {

int maskUnreliableWindows(const cv::Mat& left, const cv::Mat& left_edges, const WindowMaskConfig& c,
                          cv::Mat* disparity, cv::Mat* a, cv::Mat* b) {
  CV_Assert(left.type() == CV_8UC1 && disparity->type() == CV_32FC1 && disparity->size() == left.size());
  const cv::Size window(c.window_size, c.window_size);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int cleared = 0;
  auto clearWhere = [&](const cv::Mat& reject) {
    for (int y = 0; y < disparity->rows; ++y) {
      const uint8_t* r = reject.ptr<uint8_t>(y);
      float* d = disparity->ptr<float>(y);
      for (int x = 0; x < disparity->cols; ++x)
        if (r[x] && std::isfinite(d[x])) d[x] = nan, ++cleared;
    }
  };
  // The window's mean |edge response| (|value - cap| of the edge image), for both masks.
  cv::Mat texture;
  if ((c.saturation_level > 0 || c.texture_threshold > 0.0) && !left_edges.empty()) {
    cv::absdiff(left_edges, cv::Scalar(c.prefilter_cap), *a);
    cv::boxFilter(*a, texture, CV_32F, window, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
  }
  if (c.saturation_level > 0) {
    // The saturated share of each window (a box mean of the 0/255 mask, in grey levels); a mostly saturated
    // window is cleared only where it is also flat: at the rim of a blown-out region the unsaturated part's
    // edges still match (on KITTI, clearing those cost 1-2 points of bad-1.0).
    cv::threshold(left, *a, c.saturation_level - 1, 255, cv::THRESH_BINARY);
    cv::boxFilter(*a, *b, CV_8U, window, cv::Point(-1, -1), true, cv::BORDER_REPLICATE);
    cv::threshold(*b, *a, 255.0 * c.max_saturated_fraction, 255, cv::THRESH_BINARY);
    if (!texture.empty()) {
      cv::compare(texture, c.saturated_texture, *b, cv::CMP_LT);
      cv::bitwise_and(*a, *b, *a);
    }
    clearWhere(*a);
  }
  if (c.texture_threshold > 0.0 && !texture.empty()) {
    cv::compare(texture, c.texture_threshold, *a, cv::CMP_LT);
    clearWhere(*a);
  }
  return cleared;
}

}  // namespace stm
