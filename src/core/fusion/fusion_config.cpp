#include "stereo_terrain_mapping/core/fusion/fusion_config.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace stm {

std::string repairFusionConfig(FusionConfig* c) {
  std::ostringstream log;
  auto note = [&log](const char* what) { log << (log.tellp() > 0 ? "; " : "") << what; };
  int r = 64;
  while (r < c->volume_resolution && r < 1024) r *= 2;
  if (r != c->volume_resolution) {
    c->volume_resolution = r;
    note("volume_resolution rounded up to a power of two in [64, 1024]");
  }
  if (!(c->volume_size_m > 0.1)) { c->volume_size_m = 3.0; note("volume_size_m must exceed 0.1 m: 3 m"); }
  const double voxel = c->volume_size_m / c->volume_resolution;
  if (!(c->truncation_m >= 2.0 * voxel)) {
    c->truncation_m = 2.0 * voxel;
    note("truncation_m raised to two voxels");
  }
  if (!(c->min_depth_m > 0.0)) { c->min_depth_m = 0.1; note("min_depth_m must be > 0: 0.1 m"); }
  if (!(c->max_depth_m > c->min_depth_m)) {
    c->max_depth_m = c->min_depth_m + 1.0;
    note("max_depth_m must exceed min_depth_m");
  }
  for (int& it : c->icp_iterations)
    if (it < 0) { it = 0; note("ICP iterations must be >= 0"); }
  if (c->icp_iterations[0] < 1) { c->icp_iterations[0] = 1; note("the finest level needs an ICP iteration"); }
  if (c->icp_fine_stride < 1 || c->icp_fine_stride > 4) {
    c->icp_fine_stride = std::min(4, std::max(1, c->icp_fine_stride));
    note("icp_fine_stride clamped to 1..4");
  }
  if (c->icp_mid_stride < 1 || c->icp_mid_stride > 4) {
    c->icp_mid_stride = std::min(4, std::max(1, c->icp_mid_stride));
    note("icp_mid_stride clamped to 1..4");
  }
  if (!(c->icp_convergence > 0.0 && c->icp_convergence < 1e-2)) {
    c->icp_convergence = 1e-5;
    note("icp_convergence must be in (0, 0.01): 1e-5");
  }
  if (!(c->icp_fine_convergence > 0.0 && c->icp_fine_convergence < 1e-2)) {
    c->icp_fine_convergence = 3e-5;
    note("icp_fine_convergence must be in (0, 0.01): 3e-5");
  }
  if (!(c->icp_coarse_damping >= 0.0 && c->icp_coarse_damping <= 10.0)) {
    c->icp_coarse_damping = 0.1;
    note("icp_coarse_damping must be in [0, 10]: 0.1");
  }
  if (!(c->icp_coarse_damping_decay >= 0.0 && c->icp_coarse_damping_decay < 1.0)) {
    c->icp_coarse_damping_decay = 0.3;
    note("icp_coarse_damping_decay must be in [0, 1): 0.3");
  }
  if (c->raycast_level < 0 || c->raycast_level > 1) {
    c->raycast_level = std::min(1, std::max(0, c->raycast_level));
    note("raycast_level must be 0 or 1");
  }
  c->max_weight = std::min(255, std::max(1, c->max_weight));
  c->bilateral_radius_px = std::min(7, std::max(0, c->bilateral_radius_px));
  if (!(c->bilateral_sigma_depth_m > 0.0)) { c->bilateral_sigma_depth_m = 0.03; note("bilateral sigma: 0.03 m"); }
  if (!(c->bilateral_sigma_space_px > 0.0)) { c->bilateral_sigma_space_px = 4.5; note("bilateral sigma: 4.5 px"); }
  if (c->bilateral_sigma_depth_m > c->min_depth_m / 3.0) {
    // The filter tells a missing neighbour (0 m) from a valid one by their depth difference.
    c->bilateral_sigma_depth_m = c->min_depth_m / 3.0;
    note("bilateral_sigma_depth_m capped at a third of min_depth_m");
  }
  if (!(c->world_resolution_m > 0.0)) { c->world_resolution_m = 0.02; note("world_resolution_m: 0.02 m"); }
  if (!(c->world_keep_radius_m >= 0.0) || !std::isfinite(c->world_keep_radius_m)) {
    c->world_keep_radius_m = 30.0;
    note("world_keep_radius_m must be >= 0 (0 = keep all): 30 m");
  }
  c->lost_frames_before_reset = std::max(1, c->lost_frames_before_reset);
  if (!(c->constant_velocity_max_gap_s > 0.0)) {
    c->constant_velocity_max_gap_s = 0.5;
    note("constant_velocity_max_gap_s must be > 0: 0.5 s");
  }
  if (c->max_skipped_model_updates < 0) { c->max_skipped_model_updates = 0; note("max_skipped_model_updates >= 0"); }
  return log.str();
}

}  // namespace stm
