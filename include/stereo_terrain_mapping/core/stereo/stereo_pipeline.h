// The whole depth step for one rectified pair: edge prefilter, SAD matching (or the semi-global matcher,
// StereoConfig::matcher) with sub-pixel refinement, the
// paper's temporal/median hole filler, the speckle filter and the real images' window masks. Holds the previous frame for the temporal
// fill and every buffer, so a frame allocates nothing once sizes settle.
#pragma once

#include <opencv2/core.hpp>

#include "stereo_terrain_mapping/core/common/speckle_filter.h"
#include "stereo_terrain_mapping/core/stereo/sad_matcher.h"
#include "stereo_terrain_mapping/core/stereo/sgm_matcher.h"
#include "stereo_terrain_mapping/core/stereo/stereo_config.h"

namespace stm {

struct StereoTimings {
  double prefilter_ms = 0.0, match_ms = 0.0, filter_ms = 0.0;
  int masked_pixels = 0;  // disparities cleared by the saturation and texture masks (window_masks.h)
  double total() const { return prefilter_ms + match_ms + filter_ms; }
};

class StereoPipeline {
 public:
  explicit StereoPipeline(const StereoConfig& config = StereoConfig());
  void setConfig(const StereoConfig& config);
  const StereoConfig& config() const { return matcher_.config(); }

  // left, right: rectified CV_8UC1 of the same size. disparity: CV_32FC1 in pixels, NaN invalid.
  void process(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity);
  // Forget the previous frame (a new sequence, a time jump, a size change).
  void reset() { previous_.release(); }
  const StereoTimings& lastTimings() const { return timings_; }

 private:
  SadMatcher matcher_;
  SgmMatcher sgm_;
  cv::Mat left_edges_, right_edges_, previous_, mask_a_, mask_b_;
  SpeckleScratch speckle_scratch_;
  StereoTimings timings_;
};

}  // namespace stm
