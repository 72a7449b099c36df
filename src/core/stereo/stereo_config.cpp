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
  sgm_border_uniqueness = std::clamp(sgm_border_uniqueness, 0, 100);
  left_right_max_diff = std::max(0, left_right_max_diff);
  speckle_window_size = std::max(0, speckle_window_size);
  speckle_range = std::max(0.0, speckle_range);
  saturation_level = std::clamp(saturation_level, 0, 255);
  max_saturated_fraction = std::clamp(max_saturated_fraction, 0.0, 1.0);
  texture_threshold = std::max(0.0, texture_threshold);
  sgm_paths = sgm_paths <= 3 ? 3 : (sgm_paths <= 5 ? 4 : 8);
  sgm_window_size = std::clamp(sgm_window_size | 1, 3, 7);
  census_width = std::clamp(census_width | 1, 3, 9);
  census_height = std::clamp(census_height | 1, 3, 9);
  if (census_width * census_height - 1 > 64) census_height = 7;  // 9 x 9 does not fit: 9 x 7
  // A path cost stays at or below max cost + P2, which must fit 8 bits.
  sgm_p2 = std::clamp(sgm_p2, 2, 255 - sgmMaxCost());
  sgm_p1 = std::clamp(sgm_p1, 1, sgm_p2 - 1);
  sgm_p1_vertical = std::clamp(sgm_p1_vertical, 0, sgm_p2 - 1);
  sgm_p2_edge = std::max(0.0, sgm_p2_edge);
}

int StereoConfig::sgmMaxCost() const {
  if (sgm_cost == SgmCost::kCensus) return census_width * census_height - 1;
  return (sgm_window_size * sgm_window_size * 2 * prefilter_cap) >> kSgmSadShift;
}

}  // namespace stm
