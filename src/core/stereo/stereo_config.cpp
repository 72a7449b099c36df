#include "stereo_terrain_mapping/core/stereo/stereo_config.h"

#include <algorithm>

namespace stm {

void StereoConfig::repair() {
  window_size = std::clamp(window_size, 5, 21);
  if (window_size % 2 == 0) ++window_size;
  num_disparities = std::max(16, (num_disparities + 15) / 16 * 16);
  min_disparity = std::max(0, min_disparity);
  prefilter_cap = std::clamp(prefilter_cap, 1, 63);
  uniqueness_ratio = std::clamp(uniqueness_ratio, 0, 100);
  left_right_max_diff = std::max(0, left_right_max_diff);
  speckle_window_size = std::max(0, speckle_window_size);
  speckle_range = std::max(0.0, speckle_range);
  saturation_level = std::clamp(saturation_level, 0, 255);
  max_saturated_fraction = std::clamp(max_saturated_fraction, 0.0, 1.0);
  texture_threshold = std::max(0.0, texture_threshold);
}

}  // namespace stm
