// SAD block matcher over a disparity range, built for speed on a CPU (our own, not OpenCV's StereoBM):
// column sums updated incrementally as the window moves down, window sums updated incrementally along the
// row, every step vectorised over 16 or 32 disparities at a time with Highway (sad_kernels.h), and bands
// of rows split over threads. Sub-pixel disparity by an equiangular (or parabola) fit of the SAD costs.
#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/stereo/stereo_config.h"

namespace stm {

class SadMatcher {
 public:
  explicit SadMatcher(const StereoConfig& config = StereoConfig());
  void setConfig(const StereoConfig& config);
  const StereoConfig& config() const { return config_; }

  // left, right: prefiltered CV_8UC1 of equal size (see xSobelPrefilter). disparity: CV_32FC1, left
  // reference, pixels; NaN where no disparity was found (out of range, failed checks).
  void compute(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity);

 private:
  void computeBand(const cv::Mat& left, const cv::Mat& right_padded, int y0, int y1, int band, cv::Mat& disparity);

  StereoConfig config_;
  cv::Mat right_padded_;
  struct BandBuffers {
    std::vector<uint16_t> colsum;  // [x][d'] column sums of absolute differences
    std::vector<uint16_t> right_cost;  // left-right check: best cost per right pixel
    std::vector<uint16_t> right_index;
    std::vector<int32_t> best_index;   // per pixel of the row, d' of the left match
    std::vector<int32_t> fit_costs;    // per pixel of the row, the costs at d' - 1, d', d' + 1
  };
  std::vector<BandBuffers> bands_;
};

}  // namespace stm
