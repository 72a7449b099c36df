#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"

#include <opencv2/core/utility.hpp>

#include "stereo_terrain_mapping/core/common/speckle_filter.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/edge_prefilter.h"
#include "stereo_terrain_mapping/core/stereo/window_masks.h"

namespace stm {
namespace {
double msSince(int64 t0) { return (cv::getTickCount() - t0) * 1000.0 / cv::getTickFrequency(); }
}  // namespace

StereoPipeline::StereoPipeline(const StereoConfig& config) : matcher_(config), sgm_(config) {}

void StereoPipeline::setConfig(const StereoConfig& config) {
  matcher_.setConfig(config);
  sgm_.setConfig(config);
  reset();
}

void StereoPipeline::process(const cv::Mat& left, const cv::Mat& right, cv::Mat& disparity) {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1 && left.size() == right.size());
  const StereoConfig& c = matcher_.config();
  int64 t0 = cv::getTickCount();
  xSobelPrefilter(left, left_edges_, c.prefilter_cap);
  xSobelPrefilter(right, right_edges_, c.prefilter_cap);
  timings_.prefilter_ms = msSince(t0);
  t0 = cv::getTickCount();
  if (c.matcher == MatcherType::kSemiGlobal) sgm_.compute(left, right, left_edges_, right_edges_, disparity);
  else matcher_.compute(left_edges_, right_edges_, disparity);
  timings_.match_ms = msSince(t0);
  t0 = cv::getTickCount();
  if (previous_.size() != disparity.size()) previous_.release();
  fillDisparityHoles(disparity, previous_, c.temporal_fill, c.median_fill);
  removeSpeckles(&disparity, c.speckle_window_size, static_cast<float>(c.speckle_range), &speckle_scratch_);
  // After the fillers, so that nothing fills these windows back from their neighbours or the last frame.
  WindowMaskConfig masks;
  masks.window_size = c.window_size;
  masks.saturation_level = c.saturation_level;
  masks.max_saturated_fraction = c.max_saturated_fraction;
  masks.texture_threshold = c.texture_threshold;
  masks.prefilter_cap = c.prefilter_cap;
  timings_.masked_pixels = maskUnreliableWindows(left, left_edges_, masks, &disparity, &mask_a_, &mask_b_);
  if (c.temporal_fill) disparity.copyTo(previous_);
  timings_.filter_ms = msSince(t0);
}

}  // namespace stm
