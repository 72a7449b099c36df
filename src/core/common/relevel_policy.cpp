#include "stereo_terrain_mapping/core/common/relevel_policy.h"

#include <cmath>

namespace stm {

namespace {

bool within(const Eigen::Isometry3d& T, double max_m, double max_deg) {
  return T.translation().norm() <= max_m && Eigen::AngleAxisd(T.linear()).angle() * 180.0 / M_PI <= max_deg;
}

}  // namespace

void RelevelPolicy::start(double level_window_s, const Eigen::Isometry3d& T_map_camera,
                          const Eigen::Isometry3d& T_anchor_camera) {
  // 5 % short of the window is the window: samples straddle its ends.
  pending_ = window_s_ > 0.0 && level_window_s > 0.0 && level_window_s < 0.95 * window_s_;
  T_map_camera_start_ = T_map_camera;
  T_anchor_camera_start_ = T_anchor_camera;
}

RelevelPolicy::Action RelevelPolicy::check(bool tracked, const Eigen::Isometry3d& T_map_camera, bool head_known,
                                           const Eigen::Isometry3d& T_anchor_camera, const ImuAttitude& over_window) {
  if (!pending_) return Action::kNone;
  const bool still = tracked && head_known && within(T_map_camera_start_.inverse() * T_map_camera, still_m_, still_deg_) &&
                     within(T_anchor_camera_start_.inverse() * T_anchor_camera, still_m_, still_deg_);
  // A window the gravity estimate refused with nothing more to come (its samples spread: the body
  // accelerated) is motion too.
  if (!still || (!over_window.ok && !over_window.wait)) {
    pending_ = false;
    return Action::kMoved;
  }
  if (!over_window.ok || over_window.window_s < 0.95 * window_s_) return Action::kWait;
  pending_ = false;
  return Action::kRelevel;
}

}  // namespace stm
