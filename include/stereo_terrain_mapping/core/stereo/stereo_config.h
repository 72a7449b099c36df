// Parameters of the stereo depth step (paper section IV-A); cfg/Stereo.cfg exposes each of them.
#pragma once

namespace stm {

enum class SubpixelMethod { kEquiangular, kParabola };

struct StereoConfig {
  int min_disparity = 10;    // px; the paper searches 10-74 px, that is 0.8-4 m for its camera
  int num_disparities = 64;  // px, a multiple of 16 (the SIMD width)
  int window_size = 9;       // px, odd, 5..21: side of the SAD window
  int prefilter_cap = 31;    // horizontal Sobel response clipped to +-cap (as StereoBM's XSOBEL prefilter)
  SubpixelMethod subpixel = SubpixelMethod::kEquiangular;
  // Optional checks, off by default as in the paper ("no uniqueness, surface or texture check").
  int uniqueness_ratio = 0;    // %, 0 = off: best cost must beat the second best (outside +-1 px) by this margin
  bool left_right_check = false;
  int left_right_max_diff = 1;  // px, for the left-right check
  // The paper's filter: temporal fill from the previous frame, else 3x3 median; then a speckle filter.
  bool temporal_fill = true;
  bool median_fill = true;
  int speckle_window_size = 100;  // px, largest region removed as a speckle; 0 disables the filter
  double speckle_range = 1.0;     // px, disparity step that separates speckle regions
  // Real images (window_masks.h): no depth from flat windows more than max_saturated_fraction saturated (at or
  // above saturation_level; 0 = off) or, with a texture_threshold (mean |edge| in grey levels, 0 = off),
  // from textureless ones.
  int saturation_level = 250;
  double max_saturated_fraction = 0.5;
  double texture_threshold = 0.0;

  // Repairs values instead of failing: window forced odd and into [5, 21], disparities to a multiple of 16
  // and at least 16, min disparity non-negative, cap into [1, 63].
  void repair();
};

}  // namespace stm
