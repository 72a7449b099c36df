// Parameters of the stereo depth step (paper section IV-A); cfg/Stereo.cfg exposes each of them.
#pragma once

namespace stm {

enum class SubpixelMethod { kEquiangular, kParabola };
// kSad: the paper's local SAD on edge images (sad_matcher.h). kSemiGlobal: census costs aggregated along
// image paths with smoothness penalties (sgm_matcher.h): denser and more accurate on weak texture.
enum class MatcherType { kSad, kSemiGlobal };
// Matching cost of the semi-global mode. kEdgeSad: SAD of the edge images (offset-free, gain clipped by the
// prefilter cap) over a small window, smooth enough for the sub-pixel fit. kCensus: Hamming distance of
// census codes of the grey levels, blind to gain and offset, but its integer steps cost sub-pixel
// accuracy (bad-1.0 0.260 against 0.227 over the benchmark's 9 scenes, 4 paths).
enum class SgmCost { kEdgeSad, kCensus };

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

  MatcherType matcher = MatcherType::kSad;
  // Semi-global mode (MatcherType::kSemiGlobal). Costs and penalties are 8-bit: the edge SAD summed over
  // the window and divided by 32 (kSgmSadShift; 0-48 for 5 x 5), or census bits (0-62 for 9 x 7).
  // Paths: 3 (from the left, the right and above, in one pass down the image), 4 (and from below: two
  // passes) or 8 (and the four diagonals: two passes over stored sums).
  int sgm_paths = 4;
  SgmCost sgm_cost = SgmCost::kEdgeSad;
  int sgm_window_size = 5;    // px, odd, 3..7: the edge SAD's window
  int census_width = 9;       // px, odd; census_width * census_height - 1 <= 64 bits
  int census_height = 7;      // px, odd
  // Penalties chosen on the real pairs (Middlebury 2001/2003 and the three KITTI pairs, bad-1.0): 20 and 180
  // lowered it on every one of the 7 with 4 paths (mean 0.260 -> 0.250; 6 and 150 before), with 3 paths
  // (0.268 -> 0.261), 8 paths (0.259 -> 0.257; 8 paths do best at P1 10-14) and census (0.294 -> 0.260).
  int sgm_p1 = 20;            // cost units: penalty of a 1 px disparity step between neighbours on a path
  // P1 on the paths that step between rows (down and up the image, and the diagonals); 0: sgm_p1. The
  // ground, and whatever recedes from the camera, changes disparity from row to row by a fraction of a
  // pixel, which a path crossing the rows follows a whole step at a time, each step paying P1: it lags
  // (the path from above holds the smaller disparities of the rows above), while along a row the ground's
  // disparity barely changes. Measured (stm_stereo_benchmark, 2026-12-25; README): 3 paths at 8 bring
  // MAE on the synthetic pairs from 0.178 to 0.149 (640x480) and 0.309 to 0.224 (1024x768) and bad-1.0 on
  // KITTI 000045 and 000062 down by 1-2 points, but bad-1.0 on venus, teddy, cones and KITTI 000146 up by
  // 0.4-1.3 points; 4 paths at 10 with a uniqueness ratio of 15 are below SGBM on both figures on every
  // scene but tsukuba's MAE. Off by default, as before.
  int sgm_p1_vertical = 0;
  int sgm_p2 = 180;           // cost units: penalty of a larger step, in flat image regions
  double sgm_p2_edge = 16.0;  // grey levels: P2 halves across an intensity step this large (0 = constant P2)
  // Semi-global: disparities on the left border too, x < min + num - 1, where only candidates d <= x have a
  // right pixel. A border pixel keeps its winner among those only where the left-right check confirms it:
  // one whose match lies left of the right image would take a wrong one. StereoBM and SGBM, and the SAD
  // matcher, report nothing there (a tenth of a KITTI frame with 128 disparities).
  bool sgm_left_border = true;
  // Semi-global: the border's winners must also beat their second best (outside +-1 px) by this margin
  // (percent; uniqueness_ratio where that is larger). A border pixel whose match lies left of the right
  // image can still pass the left-right check with a wrong match 50-70 px off, which a robot reads as an
  // obstacle near the camera: such matches are ambiguous among the candidates the pixel has. Measured
  // (stm_stereo_benchmark, 4 paths, 2026-12-25; README): at 40, MAE over output pixels on KITTI 000062
  // 1.019 -> 0.925 px, 000146 0.939 -> 0.911, the synthetic 1024x768 pair 0.210 -> 0.193, teddy 0.895 ->
  // 0.866; bad-1.0 up by at most 1.0 point (000146 0.306 -> 0.316), the mean over the 9 scenes 0.169 ->
  // 0.172; pixels right of the border unchanged. 0: the left-right check alone.
  int sgm_border_uniqueness = 40;
  static constexpr int kSgmSadShift = 5;
  // The largest cost of the semi-global mode's cost (8 bits with P2 on top).
  int sgmMaxCost() const;
  // The P1 of the paths between rows: sgm_p1_vertical, or sgm_p1 where it is 0.
  int sgmP1Vertical() const { return sgm_p1_vertical > 0 ? sgm_p1_vertical : sgm_p1; }
  // The uniqueness ratio of the left border's winners: sgm_border_uniqueness, or uniqueness_ratio where that
  // is larger.
  int sgmBorderUniqueness() const {
    return sgm_border_uniqueness > uniqueness_ratio ? sgm_border_uniqueness : uniqueness_ratio;
  }

  // Repairs values instead of failing: window forced odd and into [5, 21], disparities to a multiple of 16
  // and at least 16, min disparity non-negative, cap into [1, 63], census windows odd and at most 64 bits,
  // paths 3, 4 or 8, penalties 0 < P1 < P2 <= 255 - sgmMaxCost().
  void repair();
};

}  // namespace stm
